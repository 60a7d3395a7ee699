/* Joint model -> MiGumi editor JSON (legacy envelope, module "migumi"); see
 * docs/json-interop.md. Deterministic: node ids n0001, n0002, ... in creation order,
 * positions on a grid by graph depth, numbers in shortest round-trip form. */
#include "migumi/mxg.h"
#include "json_extras.h"
#include "writer_fmt.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NONE SIZE_MAX

typedef struct enode {
    const char *type;
    mg_buf data; /* the members of the data object, without braces */
    int depth;
} enode;

typedef struct econn {
    size_t src, dst;
    const char *input;
} econn;

typedef struct ectx {
    enode *n;
    size_t nn, capn;
    econn *e;
    size_t ne, cape;
    double unit;
    mg_error *err;
    mg_status st;
    mg_buf cuts; /* members of x-migumi.cuts */
    mg_buf morph; /* members of x-migumi.morph */
} ectx;

static void efail(ectx *x, mg_status code, const char *msg)
{
    if (x->st == MG_OK)
        x->st = mg_fail(x->err, code, NULL, 0, 0, "cannot export MiGumi JSON: %s", msg);
}

static size_t node(ectx *x, const char *type, int depth)
{
    if (x->st != MG_OK)
        return NONE;
    if (x->nn == x->capn) {
        size_t nc = x->capn ? 2 * x->capn : 64;
        enode *nn = realloc(x->n, nc * sizeof *nn);
        if (!nn) {
            efail(x, MG_ERR_NOMEM, "out of memory");
            return NONE;
        }
        x->n = nn;
        x->capn = nc;
    }
    memset(&x->n[x->nn], 0, sizeof x->n[x->nn]);
    x->n[x->nn].type = type;
    x->n[x->nn].depth = depth;
    return x->nn++;
}

static void elink(ectx *x, size_t src, size_t dst, const char *input)
{
    if (x->st != MG_OK || src == NONE || dst == NONE)
        return;
    if (x->ne == x->cape) {
        size_t nc = x->cape ? 2 * x->cape : 64;
        econn *ne = realloc(x->e, nc * sizeof *ne);
        if (!ne) {
            efail(x, MG_ERR_NOMEM, "out of memory");
            return;
        }
        x->e = ne;
        x->cape = nc;
    }
    x->e[x->ne++] = (econn){src, dst, input};
}

static void put_num(ectx *x, mg_buf *b, double v)
{
    if (!isfinite(v)) {
        efail(x, MG_ERR_INPUT, "the model holds a NaN or infinite number");
        v = 0;
    }
    char s[48];
    mx_fmt_double(s, sizeof s, v);
    mg_buf_printf(b, "%s", s);
}

static mg_buf *key(ectx *x, size_t i, const char *k)
{
    if (i == NONE)
        return NULL;
    mg_buf *b = &x->n[i].data;
    if (b->len)
        mg_buf_append(b, ", ", 2);
    mg_buf_printf(b, "\"%s\": ", k);
    return b;
}

/* A length in mm, in the unit of the file. The model's coordinates are within
 * +-MG_MAX_LENGTH; sizes and heights derived from them (a box's size, a cut extended to
 * the stock's extent) within a few times that; anything larger no reader accepts, so it
 * fails the export (the importer checks the model it rebuilds against the limit). */
static void put_len_within(ectx *x, mg_buf *b, double v, double limit)
{
    if (isfinite(v) && !(fabs(v) <= limit))
        efail(x, MG_ERR_INPUT, "a length exceeds the limit of +-1000000 mm that the reader accepts");
    put_num(x, b, v / x->unit);
}

static void put_len(ectx *x, mg_buf *b, double v)
{
    put_len_within(x, b, v, 4 * MG_MAX_LENGTH);
}

/* A float in the legacy 1-element-array encoding; `len` divides by the unit. */
static void d_num(ectx *x, size_t i, const char *k, double v, bool len)
{
    mg_buf *b = key(x, i, k);
    if (!b)
        return;
    mg_buf_append(b, "[", 1);
    if (len)
        put_len(x, b, v);
    else
        put_num(x, b, v);
    mg_buf_append(b, "]", 1);
}

static void d_vec(ectx *x, size_t i, const char *k, const double *v, int n, bool len)
{
    mg_buf *b = key(x, i, k);
    if (!b)
        return;
    mg_buf_append(b, "[", 1);
    for (int m = 0; m < n; m++) {
        if (m)
            mg_buf_append(b, ", ", 2);
        if (len)
            put_len(x, b, v[m]);
        else
            put_num(x, b, v[m]);
    }
    mg_buf_append(b, "]", 1);
}

static void d_vec3(ectx *x, size_t i, const char *k, mg_vec3 v, bool len)
{
    double a[3] = {v.x, v.y, v.z};
    d_vec(x, i, k, a, 3, len);
}

static void d_str(ectx *x, size_t i, const char *k, const char *s)
{
    mg_buf *b = key(x, i, k);
    if (b)
        mx_buf_quoted(b, s ? s : "");
}

/* ---- profiles ---- */

static size_t profile(ectx *x, const mg_csg *c, int depth);
static size_t morph_profile(ectx *x, const mg_csg *c, int depth);

static size_t binary(ectx *x, const char *type, size_t a, size_t b, int depth)
{
    size_t n = node(x, type, depth);
    elink(x, a, n, "expr1");
    elink(x, b, n, "expr2");
    return n;
}

static size_t variadic(ectx *x, const char *type, const mg_csg *c, size_t from, int depth)
{
    if (c->nkids - from == 1)
        return profile(x, c->kids[from], depth);
    size_t n = node(x, type, depth);
    for (size_t k = from; k < c->nkids; k++)
        elink(x, profile(x, c->kids[k], depth + 1), n, "expr");
    return n;
}

static size_t profile(ectx *x, const mg_csg *c, int depth)
{
    if (x->st != MG_OK)
        return NONE;
    if (!c) {
        efail(x, MG_ERR_INPUT, "missing profile");
        return NONE;
    }
    switch (c->kind) {
    case MG_CSG_LOOP: {
        if (c->loop.n < 2) {
            efail(x, MG_ERR_INPUT, "a profile loop has fewer than 2 vertices");
            return NONE;
        }
        size_t n = node(x, "PolyLine2D", depth);
        mg_buf *b = key(x, n, "points");
        if (!b)
            return NONE;
        mg_buf_append(b, "[", 1);
        for (size_t k = 0; k < c->loop.n; k++) {
            const mg_vertex *v = &c->loop.v[k];
            mg_buf_append(b, k ? ", [" : "[", k ? 3 : 1);
            put_len_within(x, b, v->x, MG_MAX_LENGTH); /* a profile vertex: a model coordinate */
            mg_buf_append(b, ", ", 2);
            put_len_within(x, b, v->y, MG_MAX_LENGTH);
            mg_buf_append(b, ", ", 2);
            put_num(x, b, v->bulge);
            mg_buf_append(b, "]", 1);
        }
        mg_buf_append(b, "]", 1);
        return n;
    }
    case MG_CSG_UNION:
    case MG_CSG_INTERSECTION:
        if (c->nkids == 0) {
            efail(x, MG_ERR_INPUT, "union/intersection without operands");
            return NONE;
        }
        return variadic(x, c->kind == MG_CSG_UNION ? "Union" : "Intersection", c, 0, depth);
    case MG_CSG_DIFFERENCE: {
        if (c->nkids == 0) {
            efail(x, MG_ERR_INPUT, "difference without operands");
            return NONE;
        }
        if (c->nkids == 1)
            return profile(x, c->kids[0], depth);
        /* a - b - c ... = Difference(a, Union(b, c, ...)) */
        size_t n = node(x, "Difference", depth);
        elink(x, profile(x, c->kids[0], depth + 1), n, "expr1");
        elink(x, variadic(x, "Union", c, 1, depth + 1), n, "expr2");
        return n;
    }
    case MG_CSG_XOR: {
        if (c->nkids == 0) {
            efail(x, MG_ERR_INPUT, "xor without operands");
            return NONE;
        }
        /* xor(a, b) = Union(Difference(a, b), Difference(b, a)), folded left; the operand
         * nodes are shared (one output may feed several inputs). */
        size_t acc = profile(x, c->kids[0], depth + 3);
        for (size_t k = 1; k < c->nkids && x->st == MG_OK; k++) {
            size_t b = profile(x, c->kids[k], depth + 3);
            size_t u = node(x, "Union", depth);
            elink(x, binary(x, "Difference", acc, b, depth + 1), u, "expr");
            elink(x, binary(x, "Difference", b, acc, depth + 1), u, "expr");
            acc = u;
        }
        return acc;
    }
    case MG_CSG_COMPLEMENT: {
        if (c->nkids != 1) {
            efail(x, MG_ERR_INPUT, "complement needs one operand");
            return NONE;
        }
        size_t n = node(x, "Complement", depth);
        elink(x, profile(x, c->kids[0], depth + 1), n, "expr");
        return n;
    }
    case MG_CSG_OFFSET:
    case MG_CSG_ERODE:
    case MG_CSG_DILATE:
    case MG_CSG_OPEN:
    case MG_CSG_CLOSE:
        return morph_profile(x, c, depth);
    }
    efail(x, MG_ERR_INTERNAL, "unknown CSG node kind");
    return NONE;
}

/* Loops of a clean shape as a CSG tree MiGumi can hold: the union over even nesting
 * levels L of (union of level-L loops) minus (union of level-(L+1) loops). */
static mg_csg *shape_tree(const mg_shape *sh)
{
    int *level = calloc(sh->n ? sh->n : 1, sizeof *level);
    if (!level)
        return NULL;
    int maxl = 0;
    for (size_t i = 0; i < sh->n; i++) {
        mg_vec2 p = {sh->loops[i].v[0].x, sh->loops[i].v[0].y};
        for (size_t k = 0; k < sh->n; k++) {
            mg_shape one = {&sh->loops[k], 1};
            if (k != i && mg_shape_contains(&one, p))
                level[i]++;
        }
        maxl = level[i] > maxl ? level[i] : maxl;
    }
    mg_csg *root = mg_csg_new(MG_CSG_UNION);
    for (int l = 0; root && l <= maxl; l += 2) {
        mg_csg *pos = mg_csg_new(MG_CSG_UNION), *neg = mg_csg_new(MG_CSG_UNION);
        for (size_t i = 0; pos && neg && i < sh->n; i++) {
            if (level[i] != l && level[i] != l + 1)
                continue;
            mg_csg *leaf = mg_csg_new_loop(sh->loops[i].v, sh->loops[i].n);
            if (!leaf || mg_csg_add_kid(level[i] == l ? pos : neg, leaf, NULL) != MG_OK) {
                mg_csg_free(pos);
                pos = NULL;
            }
        }
        if (!pos || !neg) {
            mg_csg_free(pos);
            mg_csg_free(neg);
            mg_csg_free(root);
            root = NULL;
            break;
        }
        mg_csg *term = pos;
        if (neg->nkids) {
            term = mg_csg_new(MG_CSG_DIFFERENCE);
            if (!term || mg_csg_add_kid(term, pos, NULL) != MG_OK || mg_csg_add_kid(term, neg, NULL) != MG_OK) {
                mg_csg_free(term);
                mg_csg_free(root);
                root = NULL;
                break;
            }
        } else {
            mg_csg_free(neg);
        }
        if (mg_csg_add_kid(root, term, NULL) != MG_OK)
            root = NULL;
    }
    free(level);
    return root;
}

/* MiGumi has no offset/erode/dilate/open/close: the subtree is evaluated with the exact
 * kernel and written as its loops; its .mxg text goes to x-migumi.morph so that our
 * importer restores the expression itself. */
static size_t morph_profile(ectx *x, const mg_csg *c, int depth)
{
    mg_shape sh = {0};
    mg_error e;
    mg_error_clear(&e);
    if (mg_csg_eval(c, &sh, &e) != MG_OK) {
        if (x->st == MG_OK)
            x->st = mg_fail(x->err, e.code, NULL, c->line, c->col,
                            "cannot export MiGumi JSON: evaluating %s(): %s", mg_csg_kind_name(c->kind), e.msg);
        return NONE;
    }
    if (sh.n == 0) {
        mg_shape_free(&sh);
        if (x->st == MG_OK)
            x->st = mg_fail(x->err, MG_ERR_UNSUPPORTED, NULL, c->line, c->col,
                            "cannot export MiGumi JSON: %s() gives an empty shape", mg_csg_kind_name(c->kind));
        return NONE;
    }
    mg_csg *t = shape_tree(&sh);
    mg_shape_free(&sh);
    if (!t) {
        efail(x, MG_ERR_NOMEM, "out of memory");
        return NONE;
    }
    size_t n = profile(x, t->nkids == 1 ? t->kids[0] : t, depth);
    mg_csg_free(t);
    if (n == NONE)
        return NONE;
    mg_buf text = {0};
    if (mx_mxg_profile_text(c, &text, x->err) != MG_OK) {
        mg_buf_free(&text);
        if (x->st == MG_OK)
            x->st = x->err ? x->err->code : MG_ERR_INPUT;
        return NONE;
    }
    mg_buf *b = &x->morph;
    if (b->len)
        mg_buf_append(b, ",\n", 2);
    mg_buf_printf(b, "      \"n%04zu\": ", n + 1);
    mx_buf_quoted(b, text.data ? text.data : "");
    mg_buf_free(&text);
    return n;
}

/* LinkedHeightField3D(Plane3D(origin, normal), ApplyHeight(sketch, height)). The sketch
 * node is given (already built) or built from `prof`. */
static size_t lhf(ectx *x, mg_vec3 origin, mg_vec3 normal, double height, size_t sketch,
                  const mg_csg *prof, int depth)
{
    size_t l = node(x, "LinkedHeightField3D", depth);
    size_t p = node(x, "Plane3D", depth + 1);
    d_vec3(x, p, "origin", origin, true);
    d_vec3(x, p, "normal", normal, false);
    size_t a = node(x, "ApplyHeight", depth + 1);
    d_num(x, a, "height", height, true);
    elink(x, p, l, "plane");
    elink(x, a, l, "apply_height");
    if (sketch == NONE)
        sketch = profile(x, prof, depth + 2);
    elink(x, sketch, a, "expr");
    return l;
}

static size_t stock(ectx *x, const mg_stock *s, int depth)
{
    switch (s->kind) {
    case MG_STOCK_BOX: {
        /* On +Z (u = -Y, v = +X): Rectangle2D size [dy, dx], from z = min.z. */
        mg_vec3 o = {0.5 * (s->min.x + s->max.x), 0.5 * (s->min.y + s->max.y), s->min.z};
        double sz[2] = {s->max.y - s->min.y, s->max.x - s->min.x};
        if (!(sz[0] > 0 && sz[1] > 0 && s->max.z > s->min.z)) {
            efail(x, MG_ERR_INPUT, "a box stock has no volume");
            return NONE;
        }
        size_t r = node(x, "Rectangle2D", depth + 2);
        d_vec(x, r, "size", sz, 2, true);
        return lhf(x, o, (mg_vec3){0, 0, 1}, s->max.z - s->min.z, r, NULL, depth);
    }
    case MG_STOCK_CYLINDER: {
        size_t c = node(x, "Circle2D", depth + 2);
        d_num(x, c, "radius", s->radius, true);
        return lhf(x, s->base, s->axis, s->length, c, NULL, depth);
    }
    case MG_STOCK_EXTRUDE:
        return lhf(x, s->frame.origin, s->frame.n, s->height, NONE, s->profile, depth);
    }
    efail(x, MG_ERR_INTERNAL, "unknown stock kind");
    return NONE;
}

static double dot3(mg_vec3 a, mg_vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

static size_t cut(ectx *x, const mg_part *p, const mg_cut *c, int depth)
{
    /* Our cut keeps everything from z = -D up (toward the tool); MiGumi's LHF is bounded:
     * [o - D n, o]. Inside the stock they agree when o is on or outside the stock face;
     * otherwise the height is extended up to the stock's extent along n. */
    mg_vec3 n = c->frame.n, o = c->frame.origin;
    double smin, smax;
    mg_jx_stock_extent(&p->stock, n, &smin, &smax);
    double D = c->depth;
    mg_vec3 base = {o.x - D * n.x, o.y - D * n.y, o.z - D * n.z};
    double top = dot3(o, n), h = D;
    double eps = 1e-7 + 1e-12 * fabs(smax);
    if (isfinite(smax) && top < smax - eps)
        h = smax - dot3(base, n);
    if (!(h > 0)) /* depth 0 above the stock removes nothing; MiGumi needs a height > 0 */
        h = 1e-6;
    size_t l = lhf(x, base, n, h, NONE, c->profile, depth);
    if (l != NONE) {
        mg_buf *b = &x->cuts;
        if (b->len)
            mg_buf_append(b, ",\n", 2);
        mg_buf_printf(b, "      \"n%04zu\": {\"part\": ", l + 1);
        mx_buf_quoted(b, p->name ? p->name : "");
        mg_buf_printf(b, ", \"name\": ");
        mx_buf_quoted(b, c->name ? c->name : "");
        if (!isnan(c->radius)) {
            mg_buf_printf(b, ", \"radius_mm\": ");
            put_num(x, b, c->radius);
        }
        if (h != D) { /* the plane lies inside the stock: keep it for an exact round trip */
            mg_buf_printf(b, ", \"depth_mm\": ");
            put_num(x, b, D);
        }
        mg_buf_printf(b, "}");
    }
    return l;
}

/* Angles with Rx(ax) Ry(ay) Rz(az) = R. */
static void euler_decompose(const double R[3][3], double ang[3])
{
    double cb = hypot(R[0][0], R[0][1]);
    ang[1] = atan2(R[0][2], cb);
    if (cb > 1e-12) {
        ang[2] = atan2(-R[0][1], R[0][0]);
        ang[0] = atan2(-R[1][2], R[2][2]);
    } else { /* gimbal lock: put the whole in-plane turn into ax */
        ang[2] = 0.0;
        ang[0] = atan2(R[2][1], R[1][1]);
    }
}

static bool rot_identity(const double R[3][3])
{
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            if (R[a][b] != (a == b ? 1.0 : 0.0))
                return false;
    return true;
}

static void emit(ectx *x, const mg_joint *j, mg_buf *out)
{
    mg_buf_printf(out, "{\n  \"moduleList\": {\n    \"migumi\": {\n      \"nodes\": [\n");
    for (size_t i = 0; i < x->nn; i++) {
        mg_buf_printf(out, "        {\"id\": \"n%04zu\", \"name\": \"%s\", \"data\": {", i + 1, x->n[i].type);
        if (x->n[i].data.len)
            mg_buf_append(out, x->n[i].data.data, x->n[i].data.len);
        mg_buf_printf(out, "}}%s\n", i + 1 < x->nn ? "," : "");
    }
    mg_buf_printf(out, "      ],\n      \"connections\": [\n");
    for (size_t k = 0; k < x->ne; k++)
        mg_buf_printf(out,
                      "        {\"source\": \"n%04zu\", \"sourceOutput\": \"expr\", \"target\": "
                      "\"n%04zu\", \"targetInput\": \"%s\"}%s\n",
                      x->e[k].src + 1, x->e[k].dst + 1, x->e[k].input, k + 1 < x->ne ? "," : "");
    mg_buf_printf(out, "      ],\n      \"positions\": {\n");
    int maxd = 0;
    for (size_t i = 0; i < x->nn; i++)
        maxd = x->n[i].depth > maxd ? x->n[i].depth : maxd;
    long *row = calloc((size_t)maxd + 1, sizeof *row);
    if (!row) {
        efail(x, MG_ERR_NOMEM, "out of memory");
        return;
    }
    for (size_t i = 0; i < x->nn; i++) {
        int d = x->n[i].depth;
        mg_buf_printf(out, "        \"n%04zu\": {\"x\": %ld, \"y\": %ld}%s\n", i + 1, -260L * d,
                      140L * row[d]++, i + 1 < x->nn ? "," : "");
    }
    free(row);
    mg_buf_printf(out, "      }\n    }\n  },\n");

    /* Extras MiGumi cannot hold; the importer reads them back. */
    mg_buf_printf(out, "  \"%s\": {\n    \"%s\": 1,\n    \"%s\": ", MG_JX_KEY, MG_JX_VERSION, MG_JX_UNIT);
    put_num(x, out, x->unit);
    mg_buf_printf(out, ",\n    \"%s\": {", MG_JX_JOINT);
    const char *mk[5] = {"name", "japanese", "family", "source", "description"};
    const char *mv[5] = {j->meta.name, j->meta.japanese, j->meta.family, j->meta.source, j->meta.description};
    bool first = true;
    for (int k = 0; k < 5; k++) {
        if (!mv[k])
            continue;
        mg_buf_printf(out, "%s\"%s\": ", first ? "" : ", ", mk[k]);
        mx_buf_quoted(out, mv[k]);
        first = false;
    }
    mg_buf_printf(out, "},\n    \"%s\": ", MG_JX_TOOL);
    put_num(x, out, j->tool_radius);
    if (j->nbits > 1) {
        mg_buf_printf(out, ",\n    \"%s\": [", MG_JX_BITS);
        for (size_t b = 0; b < j->nbits && b < MG_MAX_BITS; b++) {
            if (b)
                mg_buf_printf(out, ", ");
            put_num(x, out, j->bits[b]);
        }
        mg_buf_printf(out, "]");
    }
    bool any_eg = false;
    for (size_t i = 0; i < j->nparts; i++)
        if (j->parts[i].allow_end_grain) {
            mg_buf_printf(out, "%s", any_eg ? ", " : ",\n    \"" MG_JX_END_GRAIN "\": [");
            mx_buf_quoted(out, j->parts[i].name ? j->parts[i].name : "");
            any_eg = true;
        }
    if (any_eg)
        mg_buf_printf(out, "]");
    mg_buf_printf(out, ",\n    \"%s\": %s,\n    \"%s\": [", MG_JX_INCH, j->units_inch ? "true" : "false",
                  MG_JX_PARAMS);
    bool firstp = true;
    for (size_t k = 0; k < j->nparams; k++) {
        if (!isfinite(j->params[k].value)) /* a vector param: informative only, skipped */
            continue;
        mg_buf_printf(out, "%s{\"name\": ", firstp ? "" : ", ");
        firstp = false;
        mx_buf_quoted(out, j->params[k].name ? j->params[k].name : "");
        mg_buf_printf(out, ", \"value\": ");
        put_num(x, out, j->params[k].value);
        mg_buf_printf(out, ", \"overridden\": %s}", j->params[k].overridden ? "true" : "false");
    }
    mg_buf_printf(out, "],\n    \"%s\": {%s", MG_JX_CUTS, x->cuts.len ? "\n" : "");
    if (x->cuts.len)
        mg_buf_append(out, x->cuts.data, x->cuts.len);
    mg_buf_printf(out, "%s}", x->cuts.len ? "\n    " : "");
    if (x->morph.len) {
        mg_buf_printf(out, ",\n    \"%s\": {\n", MG_JX_MORPH);
        mg_buf_append(out, x->morph.data, x->morph.len);
        mg_buf_printf(out, "\n    }");
    }
    mg_buf_printf(out, "\n  }\n}\n");
}

mg_status mg_json_export(const mg_joint *j, const mg_json_options *opt, mg_buf *out, mg_error *err)
{
    if (!j || !out)
        return mg_fail(err, MG_ERR_INTERNAL, NULL, 0, 0, "mg_json_export: NULL argument");
    if (j->nparts == 0)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "cannot export MiGumi JSON: the joint has no parts");
    ectx x;
    memset(&x, 0, sizeof x);
    x.unit = (opt && opt->unit_mm > 0 && isfinite(opt->unit_mm)) ? opt->unit_mm : 30.0;
    x.err = err;

    for (size_t i = 0; i < j->nparts && x.st == MG_OK; i++) {
        const mg_part *p = &j->parts[i];
        size_t rg = node(&x, "RegisterGeometry", 0);
        d_str(&x, rg, "name", p->name);
        mg_vec3 lo, hi;
        mg_stock_bbox(&p->stock, &lo, &hi);
        double bb[3] = {fmax(fabs(lo.x), fabs(hi.x)), fmax(fabs(lo.y), fabs(hi.y)), fmax(fabs(lo.z), fabs(hi.z))};
        for (int k = 0; k < 3; k++)
            if (!isfinite(bb[k]))
                bb[k] = 0;
        d_vec(&x, rg, "bbox", bb, 3, true);
        size_t sm = node(&x, "SetMaterial", 1);
        d_num(&x, sm, "material", (double)(2 + i), false);
        elink(&x, sm, rg, "expr");
        if (p->ncuts == 0) {
            elink(&x, stock(&x, &p->stock, 2), sm, "expr");
            continue;
        }
        size_t d = node(&x, "Difference", 2);
        elink(&x, d, sm, "expr");
        elink(&x, stock(&x, &p->stock, 3), d, "expr1");
        if (p->ncuts == 1) {
            elink(&x, cut(&x, p, &p->cuts[0], 3), d, "expr2");
        } else {
            size_t u = node(&x, "Union", 3);
            for (size_t k = 0; k < p->ncuts; k++)
                elink(&x, cut(&x, p, &p->cuts[k], 4), u, "expr");
            elink(&x, u, d, "expr2");
        }
    }

    /* State 0: every part, assembled. Then each state lists every part. */
    for (size_t s = 0; s <= j->nstates && x.st == MG_OK; s++) {
        double keyv = s == 0 ? 0.0 : j->states[s - 1].key;
        if (s > 0 && !(keyv > 0)) {
            efail(&x, MG_ERR_INPUT, "state keys must be > 0");
            break;
        }
        size_t rs = node(&x, "RegisterState", 0);
        d_num(&x, rs, "state", keyv, false);
        size_t parent = rs;
        const char *sock = "expr";
        if (j->nparts > 1) {
            parent = node(&x, "Union", 1);
            elink(&x, parent, rs, "expr");
        }
        for (size_t i = 0; i < j->nparts; i++) {
            int d0 = j->nparts > 1 ? 2 : 1;
            mg_xform X = s == 0 ? mg_xform_identity() : mg_joint_placement(j, i, keyv);
            bool ident = rot_identity(X.rot) && X.t.x == 0.0 && X.t.y == 0.0 && X.t.z == 0.0;
            size_t top, ng;
            bool rot = !rot_identity(X.rot);
            if (ident) {
                top = ng = node(&x, "NamedGeometry", d0);
            } else {
                /* W = EulerRotate3D(a) . Translate3D(c) = [M | M c] must be X^-1 =
                 * [R^T | -R^T t]: M = R^T (so Rx Ry Rz (a) = R) and c = -t. */
                size_t er = NONE;
                if (rot) {
                    double ang[3];
                    euler_decompose(X.rot, ang);
                    er = node(&x, "EulerRotate3D", d0);
                    d_vec(&x, er, "param", ang, 3, false);
                }
                size_t tr = node(&x, "Translate3D", d0 + rot);
                double c[3] = {-X.t.x, -X.t.y, -X.t.z};
                for (int k = 0; k < 3; k++)
                    c[k] = c[k] == 0.0 ? 0.0 : c[k];
                d_vec(&x, tr, "param", c, 3, true);
                ng = node(&x, "NamedGeometry", d0 + rot + 1);
                elink(&x, ng, tr, "expr");
                if (rot)
                    elink(&x, tr, er, "expr");
                top = rot ? er : tr;
            }
            d_str(&x, ng, "name", j->parts[i].name);
            elink(&x, top, parent, sock);
        }
    }

    size_t start = out->len;
    if (x.st == MG_OK)
        emit(&x, j, out);
    if (x.st == MG_OK && out->failed)
        x.st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t i = 0; i < x.nn; i++) {
        if (x.n[i].data.failed && x.st == MG_OK)
            x.st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        mg_buf_free(&x.n[i].data);
    }
    if ((x.cuts.failed || x.morph.failed) && x.st == MG_OK)
        x.st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    free(x.n);
    free(x.e);
    mg_buf_free(&x.cuts);
    mg_buf_free(&x.morph);
    if (x.st != MG_OK) {
        out->len = start;
        if (out->data && out->cap > start)
            out->data[start] = '\0';
    }
    return x.st;
}

mg_status mg_json_export_file(const mg_joint *j, const mg_json_options *opt, const char *path,
                              mg_error *err)
{
    mg_buf b = {0};
    mg_status s = mg_json_export(j, opt, &b, err);
    if (s == MG_OK)
        s = mg_write_file_atomic(path, b.data ? b.data : "", b.len, err);
    else if (err && !err->file[0])
        snprintf(err->file, sizeof err->file, "%s", path); /* name the output */
    mg_buf_free(&b);
    return s;
}
