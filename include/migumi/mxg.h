/* migumi mxg — the joint model and the MXG language.
 *
 * A joint is a set of parts; a part is stock minus cuts; a cut is a 2D profile (a CSG
 * tree of line/arc loops, see geom2.h) on a plane, removed from the plane to `depth`
 * against the plane normal and without end toward the tool (the normal points to the
 * side the tool comes from). Assembly states move parts away from the assembled
 * configuration (state 0, the frame every part is authored in).
 *
 * All lengths in the model are millimetres, whatever the source file's units. */
#ifndef MIGUMI_MXG_H
#define MIGUMI_MXG_H

#include "migumi/common.h"
#include "migumi/geom2.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MG_DEFAULT_TOOL_RADIUS 3.175 /* mm: a 1/4 in flat-end bit, the paper's r_d */

/* A right-handed plane frame: world = origin + x*u + y*v + z*n. */
typedef struct mg_frame {
    mg_vec3 origin, u, v, n;
} mg_frame;

/* Derive (u, v) from a normal exactly as MiGumi's LinkedHeightField3D does
 * (docs/mxg-language.md, "Frames"): aux = +Z if |n.z| < 0.999 else +X,
 * u = normalize(aux x n), v = n x u. Fails on a zero, NaN or infinite normal. */
mg_status mg_frame_from_normal(mg_vec3 origin, mg_vec3 normal, mg_frame *out, mg_error *err);
mg_vec3 mg_frame_to_world(const mg_frame *f, double x, double y, double z);
/* Local coordinates (x, y, z) of a world point. */
mg_vec3 mg_frame_to_local(const mg_frame *f, mg_vec3 p);

typedef enum mg_stock_kind {
    MG_STOCK_BOX = 0,      /* axis-aligned box [min, max] */
    MG_STOCK_CYLINDER,     /* circle of `radius` around `base`, extruded `length` along `axis` */
    MG_STOCK_EXTRUDE       /* `profile` on `frame`, extruded from z = 0 to z = height along n */
} mg_stock_kind;

typedef struct mg_stock {
    mg_stock_kind kind;
    mg_vec3 min, max;            /* box */
    mg_vec3 base, axis;          /* cylinder: base centre, unit axis */
    double radius, length;       /* cylinder */
    mg_frame frame;              /* extrude (and the derived frame of a cylinder) */
    double height;               /* extrude */
    mg_csg *profile;             /* extrude: owned */
} mg_stock;

typedef struct mg_cut {
    char *name;
    mg_frame frame;   /* origin on the cut plane; n points toward the tool */
    double depth;     /* > = 0: removed from z = -depth up (z along n), unbounded above */
    double radius;    /* per-cut bit radius override in mm; NAN = use the joint's */
    mg_csg *profile;  /* owned */
    int line, col;
} mg_cut;

typedef struct mg_part {
    char *name;
    mg_stock stock;
    mg_cut *cuts;
    size_t ncuts;
    bool allow_end_grain; /* `allow end_grain` (in the part or at the top level): the user
                           * allows setups on this part's end grain (the board clamped
                           * upright, e.g. in a box-joint fixture); the optimiser may then
                           * add cuts facing it (docs/mxg-language.md, section 6) */
    int line, col;
} mg_part;

/* Rigid placement: p_world = rot * p_assembled + t. */
typedef struct mg_xform {
    double rot[3][3];
    mg_vec3 t;
} mg_xform;

typedef struct mg_placement {
    size_t part; /* index into joint->parts */
    mg_xform x;
} mg_placement;

typedef struct mg_state {
    double key;             /* state value, > 0 (0 is the assembled state) */
    mg_placement *moves;    /* parts displaced in this state; the others stay assembled */
    size_t nmoves;
} mg_state;

typedef struct mg_meta {
    char *name, *japanese, *family, *source, *description; /* NULL when absent */
} mg_meta;

typedef struct mg_param {
    char *name;
    double value;      /* value in force (after overrides) */
    bool overridden;
} mg_param;

#define MG_MAX_BITS 8

typedef struct mg_joint {
    mg_meta meta;
    bool units_inch;        /* the source said `units in` (the model is still in mm) */
    double tool_radius;     /* mm; MG_DEFAULT_TOOL_RADIUS unless the source sets it */
    /* the bits the joint may be milled with (`tool radius R, R2, ...`): bits[0] is
     * tool_radius, the others are smaller bits a cut may get (a cut's `radius`); nbits 0
     * or 1: one bit */
    double bits[MG_MAX_BITS];
    size_t nbits;
    mg_part *parts;
    size_t nparts;
    mg_state *states;       /* sorted by key */
    size_t nstates;
    mg_param *params;
    size_t nparams;
} mg_joint;

/* ---- model (src/mxg/model.c) ---- */
mg_joint *mg_joint_new(void);
void mg_joint_free(mg_joint *j);
mg_xform mg_xform_identity(void);
mg_xform mg_xform_compose(const mg_xform *outer, const mg_xform *inner); /* outer after inner */
mg_vec3 mg_xform_apply(const mg_xform *x, mg_vec3 p);
bool mg_xform_is_identity(const mg_xform *x, double tol);
/* The rotation part alone (for directions and normals). */
mg_vec3 mg_xform_rotate(const mg_xform *x, mg_vec3 p);
/* The inverse rigid placement. */
mg_xform mg_xform_inverse(const mg_xform *x);
/* A frame carried by a rigid placement (origin moved, axes rotated). */
mg_frame mg_frame_xform(const mg_xform *x, const mg_frame *f);
/* Placement of part `part` in state `key` (identity when not displaced or key == 0). */
mg_xform mg_joint_placement(const mg_joint *j, size_t part, double key);
/* Effective radius of a cut given the radius in force (NAN = the joint's tool radius). */
double mg_cut_radius(const mg_joint *j, const mg_cut *c, double radius_in_force);
/* A cut name for part p: base if no cut of p has it, else base_2, base_3, ... */
void mg_part_unique_cut_name(const mg_part *p, const char *base, char *out, size_t cap);
/* Replace a cut's profile P by open(P, r) (P becomes its only kid; on failure P stays). */
mg_status mg_cut_wrap_open(mg_cut *c, double r, mg_error *err);
/* Append a cut to part p: frame, depth, radius (NAN = the joint's), a copy of name, and
 * profile, which it takes (freed on failure). */
mg_status mg_part_add_cut(mg_part *p, const mg_frame *frame, double depth, double radius, const char *name,
                          mg_csg *profile, mg_error *err);
/* Part index by name, or -1. */
long mg_joint_find_part(const mg_joint *j, const char *name);
/* World-space bounding box of a part's stock. */
void mg_stock_bbox(const mg_stock *s, mg_vec3 *lo, mg_vec3 *hi);
/* The extent [zbot, ztop] of a stock's bounding box along a frame's normal (its z). */
void mg_stock_extent(const mg_stock *s, const mg_frame *f, double *ztop, double *zbot);
/* End grain: a box stock whose longest side is unique (by more than 1e-6 relative) has
 * its grain along it; a cut normal n (part frame) faces the end grain when it lies within
 * about 41 degrees of that axis (|n . axis| > 0.75 |n|). Other stocks: never. */
bool mg_stock_end_grain(const mg_stock *s, mg_vec3 n);
/* Setups of a part: its distinct cut normals (unit vectors within 1e-6 are one). */
size_t mg_part_setups(const mg_part *p);
/* Every number equal within tol (mm or unitless); on mismatch writes a reason. */
bool mg_joint_equal(const mg_joint *a, const mg_joint *b, double tol, char *why, size_t whycap);

/* ---- the .mxg language (src/mxg/lexer.c, parser.c) ---- */
typedef struct mg_override {
    const char *name;
    const char *value; /* an expression, evaluated like the file's own */
} mg_override;

/* Parse .mxg text. `filename` is used in error messages. Overrides replace the value
 * of declared params (an override naming no param is an error). */
mg_status mg_mxg_parse(const char *text, size_t len, const char *filename,
                       const mg_override *ov, size_t nov, mg_joint **out, mg_error *err);
mg_status mg_mxg_load(const char *path, const mg_override *ov, size_t nov, mg_joint **out,
                      mg_error *err);

/* ---- writing .mxg text (src/mxg/writer.c) ---- */
/* Writes the evaluated model: numbers with round-trip precision, profiles as polyarc
 * leaves under CSG operators, states as rotate/move. Parses back to an equal model. */
mg_status mg_mxg_write(const mg_joint *j, mg_buf *out, mg_error *err);
mg_status mg_mxg_save(const mg_joint *j, const char *path, mg_error *err); /* atomic */

/* ---- MiGumi editor JSON (src/mxg/json_import.c, json_export.c) ---- */
typedef struct mg_json_options {
    double unit_mm;  /* millimetres per MiGumi unit; default 30 */
} mg_json_options;
/* unit_mm 30. */
mg_json_options mg_json_options_default(void);

mg_status mg_json_import(const char *text, size_t len, const char *filename,
                         const mg_json_options *opt, mg_joint **out, mg_warnings *warn,
                         mg_error *err);
mg_status mg_json_import_file(const char *path, const mg_json_options *opt, mg_joint **out,
                              mg_warnings *warn, mg_error *err);
mg_status mg_json_export(const mg_joint *j, const mg_json_options *opt, mg_buf *out,
                         mg_error *err);
mg_status mg_json_export_file(const mg_joint *j, const mg_json_options *opt, const char *path,
                              mg_error *err);

#ifdef __cplusplus
}
#endif
#endif
