/* Private to the MiGumi JSON importer (src/mxg/json_*.c), split by stage:
 * json_graph.c (the node graph: sockets, values, modules), json_sketch.c (2D sketches to
 * CSG), json_solid.c (height-field extrusions to stock and cuts, parts) and
 * json_import.c (states, extras, ranges, the entry points). */
#ifndef MG_JSON_IMPORT_H
#define MG_JSON_IMPORT_H

#include "migumi/mxg.h"

#include <jansson.h>

#define JI_MAX_DEPTH 2000 /* graph nesting limit (stack safety) */

typedef struct jnode {
    const char *id;
    const char *type; /* after the legacy renames */
    json_t *data;     /* object (possibly empty) */
    size_t *in;       /* indices of the connections into this node, in connections[] order */
    size_t nin;
    bool has_out;
    bool busy; /* on the evaluation stack (cycle detection) */
} jnode;

typedef struct jconn {
    size_t src, dst;
    const char *out;   /* sourceOutput */
    const char *input; /* targetInput */
} jconn;

typedef struct jctx {
    const char *file;
    double unit; /* mm per MiGumi unit */
    jnode *nodes;
    size_t nnodes;
    jconn *conns;
    size_t nconns;
    mg_warnings *warn;
    mg_error *err;
    int depth;
    json_t *extra_cuts; /* x-migumi.cuts: { lhf node id: {name, radius_mm} } or NULL */
    json_t *extra_morph; /* x-migumi.morph: { sketch node id: .mxg profile text } or NULL */
    json_t *extra_end_grain; /* x-migumi.allow_end_grain: [part name] or NULL */
} jctx;

typedef struct jval {
    int n;
    double v[4];
} jval;

#define NFAIL(c, i, code, ...) mg_fail_node((c)->err, (code), (c)->file, (c)->nodes[i].id, __VA_ARGS__)

typedef struct jpart {
    char *json_name; /* as in the file */
    mg_part part;
} jpart;

typedef struct idrec {
    const char *id;
    size_t idx;
} idrec;

/* ---- the node graph (json_graph.c) */
bool ji_is_known(const char *t);
bool ji_is(const jctx *c, size_t i, const char *t);
mg_status ji_bad_type(jctx *c, size_t i, const char *what);
mg_status ji_enter(jctx *c, size_t i);
void ji_leave(jctx *c, size_t i);
long ji_find_conn(const jctx *c, size_t i, const char *name, const char *alias);
json_t *ji_find_data(const jctx *c, size_t i, const char *name, const char *alias);
json_t *ji_untag(json_t *j);
bool ji_parse_jval(json_t *j, jval *out);
mg_status ji_get_num(jctx *c, size_t i, const char *sock, const char *alias, int want, jval *out);
mg_status ji_get_scalar(jctx *c, size_t i, const char *sock, const char *alias, double *v);
mg_status ji_get_str(jctx *c, size_t i, const char *sock, const char **out);
mg_status ji_get_input(jctx *c, size_t i, const char *name, const char *alias, size_t *src);
mg_status ji_eval_value(jctx *c, size_t i, const char *out_sock, jval *out);
mg_status ji_load_module(jctx *c, json_t *mod, idrec **ids_out);
json_t *ji_pick_module(jctx *c, json_t *root, const char **mname);

/* ---- 2D sketches (json_sketch.c) */
mg_status ji_oom(jctx *c);
mg_status ji_xform2(jctx *c, size_t i, mg_csg *t, const double A[2][2], mg_vec2 off);
mg_status ji_eval2d(jctx *c, size_t i, mg_csg **out);

/* ---- extrusions and parts (json_solid.c) */
mg_xform ji_euler_shape(double ax, double ay, double az);
bool ji_ident_ok(const char *s);
char *ji_sanitize_name(const char *s);
void ji_part_free(mg_part *p);
mg_status ji_build_part(jctx *c, size_t i, const char *name, mg_part *P);
mg_vec3 ji_rot_apply(const double R[3][3], mg_vec3 p);

#endif
