/* MiGumi editor JSON -> joint model (docs/json-interop.md; the format itself is described
 * in the shared docs/migumi-json.md).
 *
 * The node graph is evaluated symbolically: parameter sockets (connection beats data),
 * 2D sketches lowered to loop leaves in millimetres, parts recognised as
 * Difference(stock LHF, cut LHFs), RegisterState placement trees turned into rigid
 * placements. All state lives in one context struct; nothing global. */
#include "migumi/mxg.h"
#include "json_extras.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
} jctx;

typedef struct jval {
    int n;
    double v[4];
} jval;

#define NFAIL(c, i, code, ...) mg_fail_node((c)->err, (code), (c)->file, (c)->nodes[i].id, __VA_ARGS__)

static const char *const known_types[] = {
    "RegisterGeometry", "RegisterState", "NamedGeometry", "SetMaterial", "MarkerNode",
    "LinkedHeightField3D", "ApplyHeight", "PlaneV23D", "Rectangle2D", "Box2D", "Circle2D",
    "Trapezoid2D", "PolyLine2D", "PolyArc2D", "NullExpression2D", "Union", "Intersection",
    "Difference", "Complement", "Translate2D", "EulerRotate2D", "Scale2D", "Dilate2D",
    "Translate3D", "EulerRotate3D", "Box3D", "Cuboid3D", "Float", "Vec2", "Vec3", "Vec4",
    "UniformFloat", "UniformVec2", "UniformVec3", "BinaryOperator", "SplitVec2D", "SplitVec3D",
    "SplitVec4D", "RegisterMaterial"};

static bool is_known(const char *t)
{
    for (size_t i = 0; i < sizeof known_types / sizeof known_types[0]; i++)
        if (strcmp(t, known_types[i]) == 0)
            return true;
    return false;
}

static bool is(const jctx *c, size_t i, const char *t)
{
    return strcmp(c->nodes[i].type, t) == 0;
}

/* "unknown node type 'X'" for unknown types, else "node type 'X' cannot be used as WHAT". */
static mg_status bad_type(jctx *c, size_t i, const char *what)
{
    if (!is_known(c->nodes[i].type))
        return NFAIL(c, i, MG_ERR_INPUT, "unknown node type '%s'", c->nodes[i].type);
    return NFAIL(c, i, MG_ERR_UNSUPPORTED, "node type '%s' cannot be used as %s", c->nodes[i].type,
                 what);
}

static mg_status enter(jctx *c, size_t i)
{
    if (c->nodes[i].busy)
        return NFAIL(c, i, MG_ERR_INPUT, "cycle in the connections through this %s node",
                     c->nodes[i].type);
    if (c->depth >= JI_MAX_DEPTH)
        return NFAIL(c, i, MG_ERR_INPUT, "node graph nested more than %d deep", JI_MAX_DEPTH);
    c->nodes[i].busy = true;
    c->depth++;
    return MG_OK;
}

static void leave(jctx *c, size_t i)
{
    c->nodes[i].busy = false;
    c->depth--;
}

/* ---- sockets ---- */

static bool sock_is(const char *s, const char *name, const char *alias)
{
    return strcmp(s, name) == 0 || (alias && strcmp(s, alias) == 0);
}

/* First connection into socket `name` (or its legacy alias); returns its index or -1. */
static long find_conn(const jctx *c, size_t i, const char *name, const char *alias)
{
    const jnode *n = &c->nodes[i];
    for (size_t k = 0; k < n->nin; k++)
        if (sock_is(c->conns[n->in[k]].input, name, alias))
            return (long)n->in[k];
    return -1;
}

static json_t *find_data(const jctx *c, size_t i, const char *name, const char *alias)
{
    json_t *d = json_object_get(c->nodes[i].data, name);
    if (!d && alias)
        d = json_object_get(c->nodes[i].data, alias);
    return d;
}

/* Unwrap asmblr's tagged encoding {"type": ..., "data": ...}. */
static json_t *untag(json_t *j)
{
    for (int k = 0; k < 4 && json_is_object(j); k++) {
        json_t *d = json_object_get(j, "data");
        if (!d || !json_is_string(json_object_get(j, "type")))
            break;
        j = d;
    }
    return j;
}

/* A number, a 1-element array (scalar) or an array of 2..4 numbers. */
static bool parse_jval(json_t *j, jval *out)
{
    j = untag(j);
    if (json_is_number(j)) {
        out->n = 1;
        out->v[0] = json_number_value(j);
        return true;
    }
    if (!json_is_array(j))
        return false;
    size_t n = json_array_size(j);
    if (n < 1 || n > 4)
        return false;
    for (size_t k = 0; k < n; k++) {
        json_t *e = untag(json_array_get(j, k));
        if (json_is_array(e) && json_array_size(e) == 1)
            e = untag(json_array_get(e, 0));
        if (!json_is_number(e))
            return false;
        out->v[k] = json_number_value(e);
    }
    out->n = (int)n;
    return true;
}

static mg_status eval_value(jctx *c, size_t i, const char *out_sock, jval *out);

/* want: 1 = number, 2..4 = vector of that size, 0 = either. */
static mg_status get_num(jctx *c, size_t i, const char *sock, const char *alias, int want, jval *out)
{
    long k = find_conn(c, i, sock, alias);
    mg_status s;
    if (k >= 0) {
        s = eval_value(c, c->conns[k].src, c->conns[k].out, out);
        if (s != MG_OK)
            return s;
    } else {
        json_t *d = find_data(c, i, sock, alias);
        if (!d)
            return NFAIL(c, i, MG_ERR_INPUT, "%s: missing parameter '%s'", c->nodes[i].type, sock);
        if (!parse_jval(d, out))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' is not a number or a vector",
                         c->nodes[i].type, sock);
    }
    for (int m = 0; m < out->n; m++)
        if (!isfinite(out->v[m]))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' is not finite", c->nodes[i].type, sock);
    if (want == 1 && out->n != 1)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' must be a number, got %d values",
                     c->nodes[i].type, sock, out->n);
    if (want > 1 && out->n != want)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' must be a %d-vector, got %d value%s",
                     c->nodes[i].type, sock, want, out->n, out->n == 1 ? "" : "s");
    return MG_OK;
}

static mg_status get_scalar(jctx *c, size_t i, const char *sock, const char *alias, double *v)
{
    jval j;
    mg_status s = get_num(c, i, sock, alias, 1, &j);
    if (s == MG_OK)
        *v = j.v[0];
    return s;
}

static mg_status get_str(jctx *c, size_t i, const char *sock, const char **out)
{
    if (find_conn(c, i, sock, NULL) >= 0)
        return NFAIL(c, i, MG_ERR_UNSUPPORTED, "%s: parameter '%s' must be a literal string, not a "
                     "connection", c->nodes[i].type, sock);
    json_t *d = untag(find_data(c, i, sock, NULL));
    if (json_is_array(d) && json_array_size(d) == 1)
        d = untag(json_array_get(d, 0));
    if (!d)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: missing parameter '%s'", c->nodes[i].type, sock);
    if (!json_is_string(d))
        return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' must be a string", c->nodes[i].type, sock);
    *out = json_string_value(d);
    return MG_OK;
}

/* The node feeding socket `name` (required). */
static mg_status get_input(jctx *c, size_t i, const char *name, const char *alias, size_t *src)
{
    long k = find_conn(c, i, name, alias);
    if (k < 0)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: missing input '%s'", c->nodes[i].type, name);
    *src = c->conns[k].src;
    return MG_OK;
}

/* ---- variable nodes ---- */

static mg_status binop(jctx *c, size_t i, jval *out)
{
    const char *op = NULL;
    json_t *o = untag(find_data(c, i, "op", "operator"));
    if (json_is_string(o))
        op = json_string_value(o);
    if (!op)
        return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: missing parameter 'op'");
    int kind;
    if (!strcmp(op, "ADD") || !strcmp(op, "add") || !strcmp(op, "+"))
        kind = 0;
    else if (!strcmp(op, "SUB") || !strcmp(op, "sub") || !strcmp(op, "-"))
        kind = 1;
    else if (!strcmp(op, "MUL") || !strcmp(op, "mul") || !strcmp(op, "*"))
        kind = 2;
    else if (!strcmp(op, "DIV") || !strcmp(op, "div") || !strcmp(op, "/"))
        kind = 3;
    else
        return NFAIL(c, i, MG_ERR_UNSUPPORTED, "BinaryOperator: unsupported operator '%s' (ADD, SUB, "
                     "MUL, DIV)", op);
    jval a, b;
    mg_status s = get_num(c, i, "expr_0", "expr1", 0, &a);
    if (s == MG_OK)
        s = get_num(c, i, "expr_1", "expr2", 0, &b);
    if (s != MG_OK)
        return s;
    if (a.n != b.n && a.n != 1 && b.n != 1)
        return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: operands of sizes %d and %d", a.n, b.n);
    out->n = a.n > b.n ? a.n : b.n;
    for (int k = 0; k < out->n; k++) {
        double x = a.v[a.n == 1 ? 0 : k], y = b.v[b.n == 1 ? 0 : k], r;
        switch (kind) {
        case 0: r = x + y; break;
        case 1: r = x - y; break;
        case 2: r = x * y; break;
        default:
            if (y == 0.0)
                return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: division by zero");
            r = x / y;
        }
        if (!isfinite(r))
            return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: result is not finite");
        out->v[k] = r;
    }
    return MG_OK;
}

static mg_status eval_value_inner(jctx *c, size_t i, const char *out_sock, jval *out)
{
    static const char *const comp[4] = {"x", "y", "z", "w"};
    static const char *const legacy[4] = {"value_1", "value_2", "value_3", "value_4"};
    const char *t = c->nodes[i].type;
    if (!strcmp(t, "Float") || !strcmp(t, "UniformFloat"))
        return get_num(c, i, "value", NULL, 1, out);
    if (!strcmp(t, "UniformVec2"))
        return get_num(c, i, "value", NULL, 2, out);
    if (!strcmp(t, "UniformVec3"))
        return get_num(c, i, "value", NULL, 3, out);
    if (!strcmp(t, "Vec2") || !strcmp(t, "Vec3") || !strcmp(t, "Vec4")) {
        int n = t[3] - '0';
        out->n = n;
        for (int k = 0; k < n; k++) {
            mg_status s = get_scalar(c, i, comp[k], legacy[k], &out->v[k]);
            if (s != MG_OK)
                return s;
        }
        return MG_OK;
    }
    if (!strcmp(t, "BinaryOperator"))
        return binop(c, i, out);
    if (!strncmp(t, "SplitVec", 8)) {
        int n = t[8] - '0';
        jval v;
        mg_status s = get_num(c, i, "expr", NULL, n, &v);
        if (s != MG_OK)
            return s;
        for (int k = 0; k < n; k++)
            if (out_sock && (!strcmp(out_sock, legacy[k]) || !strcmp(out_sock, comp[k]))) {
                out->n = 1;
                out->v[0] = v.v[k];
                return MG_OK;
            }
        return NFAIL(c, i, MG_ERR_INPUT, "%s: no output '%s'", t, out_sock ? out_sock : "");
    }
    return bad_type(c, i, "a parameter value");
}

static mg_status eval_value(jctx *c, size_t i, const char *out_sock, jval *out)
{
    mg_status s = enter(c, i);
    if (s != MG_OK)
        return s;
    s = eval_value_inner(c, i, out_sock, out);
    leave(c, i);
    return s;
}

/* ---- 2D sketches (NULL result = the empty shape) ---- */

static mg_status oom(jctx *c)
{
    return mg_fail(c->err, MG_ERR_NOMEM, c->file, 0, 0, "out of memory");
}

/* A loop leaf; it must enclose some area (as in the .mxg language, with a 100x margin
 * for rounding): chord polygon plus the circular segments of the arcs, against the
 * loop's extent. */
static mg_status leaf(jctx *c, size_t i, const mg_vertex *v, size_t m, mg_csg **out)
{
    double area = 0, ext = 0;
    for (size_t k = 0; k < m; k++) {
        mg_vertex a = v[k], b = v[(k + 1) % m];
        ext = fmax(ext, fmax(fabs(a.x - v[0].x), fabs(a.y - v[0].y)));
        area += 0.5 * (a.x * b.y - b.x * a.y);
        if (a.bulge != 0.0) {
            double chord = hypot(b.x - a.x, b.y - a.y), th = 4.0 * atan(a.bulge), sh = sin(0.5 * th);
            if (sh != 0.0) {
                double r = chord / (2.0 * sh);
                area += 0.5 * r * r * (th - sin(th));
            }
        }
    }
    if (!(fabs(area) > 1e-10 * ext * ext) || !isfinite(area))
        return NFAIL(c, i, MG_ERR_INPUT, "%s: the shape encloses no area (or is too small or too large)",
                     c->nodes[i].type);
    *out = mg_csg_new_loop(v, m);
    return *out ? MG_OK : oom(c);
}

static mg_status xform2(jctx *c, size_t i, mg_csg *t, const double A[2][2], mg_vec2 off)
{
    if (!t)
        return MG_OK;
    mg_error e;
    mg_error_clear(&e);
    if (mg_csg_transform(t, A, off, &e) != MG_OK)
        return NFAIL(c, i, e.code, "%s: %s", c->nodes[i].type, e.msg);
    return MG_OK;
}

static mg_status eval2d(jctx *c, size_t i, mg_csg **out);

static mg_status polyline(jctx *c, size_t i, mg_csg **out)
{
    if (find_conn(c, i, "points", NULL) >= 0)
        return NFAIL(c, i, MG_ERR_UNSUPPORTED, "%s: 'points' must be literal data, not a connection",
                     c->nodes[i].type);
    json_t *pts = untag(find_data(c, i, "points", NULL));
    if (!pts)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: missing parameter 'points'", c->nodes[i].type);
    if (!json_is_array(pts))
        return NFAIL(c, i, MG_ERR_INPUT, "%s: 'points' must be a list of [x, y, bulge]", c->nodes[i].type);
    size_t n = json_array_size(pts);
    mg_vertex *v = calloc(n ? n : 1, sizeof *v);
    if (!v)
        return oom(c);
    for (size_t k = 0; k < n; k++) {
        jval p;
        if (!parse_jval(json_array_get(pts, k), &p) || p.n < 2 || p.n > 3) {
            free(v);
            return NFAIL(c, i, MG_ERR_INPUT, "%s: point %zu is not [x, y, bulge]", c->nodes[i].type, k);
        }
        v[k].x = p.v[0];
        v[k].y = p.v[1];
        v[k].bulge = p.n == 3 ? p.v[2] : 0.0;
        if (!isfinite(v[k].x) || !isfinite(v[k].y) || !isfinite(v[k].bulge)) {
            free(v);
            return NFAIL(c, i, MG_ERR_INPUT, "%s: point %zu is not finite", c->nodes[i].type, k);
        }
        double ab = fabs(v[k].bulge);
        if (ab > 1e6) { /* the .mxg language's limit */
            free(v);
            return NFAIL(c, i, MG_ERR_INPUT, "%s: point %zu: |bulge| %g exceeds 1e6", c->nodes[i].type, k, ab);
        }
    }
    /* Skip zero-length segments (a repeated vertex; also a last point equal to the first):
     * drop the segment's start vertex, the next one continues at the same place. */
    size_t m = n, dropped = 0;
    for (bool again = true; again && m > 1;) {
        again = false;
        for (size_t k = 0; k < m && m > 1; k++) {
            const mg_vertex *a = &v[k], *b = &v[(k + 1) % m];
            if (a->x == b->x && a->y == b->y) {
                memmove(&v[k], &v[k + 1], (m - k - 1) * sizeof *v);
                m--;
                dropped++;
                again = true;
                break;
            }
        }
    }
    if (dropped)
        mg_warn(c->warn, "node %s: %s: skipped %zu zero-length segment%s", c->nodes[i].id,
                c->nodes[i].type, dropped, dropped == 1 ? "" : "s");
    if (m < 2) {
        free(v);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: needs at least 2 distinct points", c->nodes[i].type);
    }
    for (size_t k = 0; k < m; k++) {
        v[k].x *= c->unit;
        v[k].y *= c->unit;
    }
    mg_status s = leaf(c, i, v, m, out);
    free(v);
    return s;
}

static mg_status combine(jctx *c, size_t i, mg_csg_kind kind, mg_csg **out)
{
    const jnode *n = &c->nodes[i];
    mg_csg *res = mg_csg_new(kind);
    if (!res)
        return oom(c);
    size_t seen = 0;
    bool empty = false;
    for (size_t k = 0; k < n->nin; k++) {
        const jconn *e = &c->conns[n->in[k]];
        if (strcmp(e->input, "expr") != 0)
            continue;
        seen++;
        mg_csg *kid = NULL;
        mg_status s = eval2d(c, e->src, &kid);
        if (s != MG_OK) {
            mg_csg_free(res);
            return s;
        }
        if (!kid) {
            empty = true;
            continue;
        }
        if (mg_csg_add_kid(res, kid, NULL) != MG_OK) {
            mg_csg_free(res);
            return oom(c);
        }
    }
    if (seen == 0) {
        mg_csg_free(res);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: no inputs connected to 'expr'", n->type);
    }
    if ((kind == MG_CSG_INTERSECTION && empty) || res->nkids == 0) {
        mg_csg_free(res);
        *out = NULL;
        return MG_OK;
    }
    if (res->nkids == 1) { /* a one-input Union / Intersection is the identity */
        *out = res->kids[0];
        res->nkids = 0;
        mg_csg_free(res);
        return MG_OK;
    }
    *out = res;
    return MG_OK;
}

static mg_status difference(jctx *c, size_t i, mg_csg **out)
{
    size_t ia, ib;
    mg_status s = get_input(c, i, "expr_0", "expr1", &ia);
    if (s == MG_OK)
        s = get_input(c, i, "expr_1", "expr2", &ib);
    if (s != MG_OK)
        return s;
    mg_csg *a = NULL, *b = NULL;
    s = eval2d(c, ia, &a);
    if (s == MG_OK)
        s = eval2d(c, ib, &b);
    if (s != MG_OK || !a || !b) {
        mg_csg_free(b);
        *out = s == MG_OK ? a : NULL;
        if (s != MG_OK)
            mg_csg_free(a);
        return s;
    }
    mg_csg *d = mg_csg_new(MG_CSG_DIFFERENCE);
    if (!d || mg_csg_add_kid(d, a, NULL) != MG_OK) {
        if (!d)
            mg_csg_free(a);
        mg_csg_free(d);
        mg_csg_free(b);
        return oom(c);
    }
    /* Difference(A, Union(B, C, ...)) is our n-ary difference A - B - C - ... */
    if (b->kind == MG_CSG_UNION) {
        for (size_t k = 0; k < b->nkids; k++) {
            if (mg_csg_add_kid(d, b->kids[k], NULL) != MG_OK) {
                for (size_t m = k + 1; m < b->nkids; m++)
                    mg_csg_free(b->kids[m]);
                b->nkids = 0;
                mg_csg_free(b);
                mg_csg_free(d);
                return oom(c);
            }
        }
        b->nkids = 0;
        mg_csg_free(b);
    } else if (mg_csg_add_kid(d, b, NULL) != MG_OK) {
        mg_csg_free(d);
        return oom(c);
    }
    *out = d;
    return MG_OK;
}

static mg_status eval2d_inner(jctx *c, size_t i, mg_csg **out)
{
    const char *t = c->nodes[i].type;
    double u = c->unit;
    mg_status s;
    *out = NULL;
    if (!strcmp(t, "Rectangle2D") || !strcmp(t, "Box2D")) {
        jval sz;
        if ((s = get_num(c, i, "size", NULL, 2, &sz)) != MG_OK)
            return s;
        if (!(sz.v[0] > 0 && sz.v[1] > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: size must be positive, got [%g, %g]", t, sz.v[0], sz.v[1]);
        double w = 0.5 * sz.v[0] * u, h = 0.5 * sz.v[1] * u;
        mg_vertex v[4] = {{-w, -h, 0}, {w, -h, 0}, {w, h, 0}, {-w, h, 0}};
        return leaf(c, i, v, 4, out);
    }
    if (!strcmp(t, "Circle2D")) {
        double r;
        if ((s = get_scalar(c, i, "radius", NULL, &r)) != MG_OK)
            return s;
        if (!(r > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "Circle2D: radius must be positive, got %g", r);
        mg_vertex v[2] = {{-r * u, 0, 1}, {r * u, 0, 1}};
        return leaf(c, i, v, 2, out);
    }
    if (!strcmp(t, "Trapezoid2D")) {
        double r1, r2, h;
        if ((s = get_scalar(c, i, "r1", NULL, &r1)) != MG_OK ||
            (s = get_scalar(c, i, "r2", NULL, &r2)) != MG_OK ||
            (s = get_scalar(c, i, "height", NULL, &h)) != MG_OK)
            return s;
        if (r1 < 0 || r2 < 0 || !(r1 + r2 > 0) || !(h > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "Trapezoid2D: needs r1, r2 >= 0 (not both 0) and height > 0");
        mg_vertex v[4];
        size_t n = 0;
        v[n++] = (mg_vertex){-r1 * u, -h * u, 0};
        if (r1 > 0)
            v[n++] = (mg_vertex){r1 * u, -h * u, 0};
        v[n++] = (mg_vertex){r2 * u, h * u, 0};
        if (r2 > 0)
            v[n++] = (mg_vertex){-r2 * u, h * u, 0};
        return leaf(c, i, v, n, out);
    }
    if (!strcmp(t, "PolyLine2D") || !strcmp(t, "PolyArc2D"))
        return polyline(c, i, out);
    if (!strcmp(t, "NullExpression2D"))
        return MG_OK;
    if (!strcmp(t, "Union"))
        return combine(c, i, MG_CSG_UNION, out);
    if (!strcmp(t, "Intersection"))
        return combine(c, i, MG_CSG_INTERSECTION, out);
    if (!strcmp(t, "Difference"))
        return difference(c, i, out);
    if (!strcmp(t, "MarkerNode")) {
        size_t k;
        if ((s = get_input(c, i, "expr", NULL, &k)) != MG_OK)
            return s;
        return eval2d(c, k, out);
    }
    size_t k;
    if (!strcmp(t, "Complement") || !strcmp(t, "Translate2D") || !strcmp(t, "EulerRotate2D") ||
        !strcmp(t, "Scale2D") || !strcmp(t, "Dilate2D")) {
        if ((s = get_input(c, i, "expr", NULL, &k)) != MG_OK)
            return s;
    } else {
        return bad_type(c, i, "a 2D shape");
    }
    /* Parameters first, so a missing one is reported before the sub-tree is built. */
    jval p = {0, {0}};
    if (!strcmp(t, "Translate2D"))
        s = get_num(c, i, "offset", "param", 2, &p);
    else if (!strcmp(t, "EulerRotate2D"))
        s = get_num(c, i, "angle", "param", 1, &p);
    else if (!strcmp(t, "Scale2D"))
        s = get_num(c, i, "scale", "param", 0, &p);
    else if (!strcmp(t, "Dilate2D"))
        s = get_num(c, i, "k", NULL, 1, &p);
    if (s != MG_OK)
        return s;
    mg_csg *kid = NULL;
    if ((s = eval2d(c, k, &kid)) != MG_OK)
        return s;
    if (!strcmp(t, "Complement")) {
        if (!kid)
            return NFAIL(c, i, MG_ERR_UNSUPPORTED, "Complement of an empty shape (the whole plane)");
        mg_csg *cm = mg_csg_new(MG_CSG_COMPLEMENT);
        if (!cm || mg_csg_add_kid(cm, kid, NULL) != MG_OK) {
            if (!cm)
                mg_csg_free(kid);
            mg_csg_free(cm);
            return oom(c);
        }
        *out = cm;
        return MG_OK;
    }
    if (!strcmp(t, "Dilate2D")) {
        if (!kid)
            return MG_OK;
        mg_csg *off = mg_csg_new(MG_CSG_OFFSET);
        if (!off || mg_csg_add_kid(off, kid, NULL) != MG_OK) {
            if (!off)
                mg_csg_free(kid);
            mg_csg_free(off);
            return oom(c);
        }
        off->amount = p.v[0] * u;
        *out = off;
        return MG_OK;
    }
    double A[2][2] = {{1, 0}, {0, 1}};
    mg_vec2 off = {0, 0};
    if (!strcmp(t, "Translate2D")) {
        off.x = p.v[0] * u;
        off.y = p.v[1] * u;
    } else if (!strcmp(t, "EulerRotate2D")) {
        /* GLSL convention: p_child = R(+a) p, i.e. the shape turns by -a. */
        double a = -p.v[0];
        A[0][0] = cos(a);
        A[0][1] = -sin(a);
        A[1][0] = sin(a);
        A[1][1] = cos(a);
    } else { /* Scale2D */
        if (p.n > 2 || p.v[0] == 0.0 || (p.n == 2 && p.v[1] == 0.0)) {
            mg_csg_free(kid);
            return NFAIL(c, i, MG_ERR_INPUT, "Scale2D: scale must be a non-zero number or 2-vector");
        }
        A[0][0] = p.v[0];
        A[1][1] = p.n == 2 ? p.v[1] : p.v[0];
    }
    if ((s = xform2(c, i, kid, A, off)) != MG_OK) {
        mg_csg_free(kid);
        return s;
    }
    *out = kid;
    return MG_OK;
}

/* A profile our exporter evaluated (it had offset/erode/dilate/open/close, which MiGumi
 * lacks) carries its .mxg text in x-migumi.morph: restore that expression when it still
 * describes the geometry in the file (same area to 1e-6), so edits made in the editor win. */
static void restore_morph(jctx *c, size_t i, mg_csg **out)
{
    json_t *t = c->extra_morph ? json_object_get(c->extra_morph, c->nodes[i].id) : NULL;
    if (!json_is_string(t))
        return;
    mg_buf prog = {0};
    mg_buf_printf(&prog, "part p {\n  stock box(min = [0, 0, 0], max = [1, 1, 1])\n  cut c {\n"
                         "    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1\n    profile %s\n  }\n}\n",
                  json_string_value(t));
    mg_joint *j = NULL;
    mg_shape a = {0}, b = {0};
    bool ok = !prog.failed && mg_mxg_parse(prog.data, prog.len, "x-migumi.morph", NULL, 0, &j, NULL) == MG_OK &&
              mg_csg_eval(*out, &a, NULL) == MG_OK && mg_csg_eval(j->parts[0].cuts[0].profile, &b, NULL) == MG_OK;
    if (ok) {
        double aa = mg_shape_area(&a), ab = mg_shape_area(&b);
        ok = fabs(aa - ab) <= 1e-6 * fmax(1.0, fabs(aa));
    }
    if (ok) {
        mg_csg_free(*out);
        *out = j->parts[0].cuts[0].profile;
        j->parts[0].cuts[0].profile = NULL;
    } else {
        mg_warn(c->warn, "node %s: the x-migumi morphology expression no longer matches the sketch; "
                "kept the sketch's loops", c->nodes[i].id);
    }
    mg_shape_free(&a);
    mg_shape_free(&b);
    mg_joint_free(j);
    mg_buf_free(&prog);
}

static mg_status eval2d(jctx *c, size_t i, mg_csg **out)
{
    mg_status s = enter(c, i);
    if (s != MG_OK)
        return s;
    s = eval2d_inner(c, i, out);
    if (s == MG_OK)
        restore_morph(c, i, out);
    leave(c, i);
    if (s != MG_OK) {
        mg_csg_free(*out);
        *out = NULL;
    }
    return s;
}

/* ---- 3D: LHF extrusions, parts ---- */

static double dot3(mg_vec3 a, mg_vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

static mg_vec3 cross3(mg_vec3 a, mg_vec3 b)
{
    return (mg_vec3){a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

static mg_vec3 rot_apply(const double R[3][3], mg_vec3 p)
{
    return (mg_vec3){R[0][0] * p.x + R[0][1] * p.y + R[0][2] * p.z,
                     R[1][0] * p.x + R[1][1] * p.y + R[1][2] * p.z,
                     R[2][0] * p.x + R[2][1] * p.y + R[2][2] * p.z};
}

/* Rx(ax) Ry(ay) Rz(az): how EulerRotate3D transforms a shape in the GLSL renderer. */
static mg_xform euler_shape(double ax, double ay, double az)
{
    double ca = cos(ax), sa = sin(ax), cb = cos(ay), sb = sin(ay), cc = cos(az), sc = sin(az);
    mg_xform x = mg_xform_identity();
    x.rot[0][0] = cb * cc;
    x.rot[0][1] = -cb * sc;
    x.rot[0][2] = sb;
    x.rot[1][0] = ca * sc + sa * sb * cc;
    x.rot[1][1] = ca * cc - sa * sb * sc;
    x.rot[1][2] = -sa * cb;
    x.rot[2][0] = sa * sc - ca * sb * cc;
    x.rot[2][1] = sa * cc + ca * sb * sc;
    x.rot[2][2] = ca * cb;
    return x;
}

/* One LinkedHeightField3D after the geometry transforms above it are baked in. */
typedef struct rawlhf {
    size_t node;
    mg_frame f; /* origin o, unit normal n, (u, v) derived from n */
    double h;   /* mm, > 0 */
    mg_csg *prof;
} rawlhf;

typedef struct pbuild {
    bool has_stock;
    rawlhf stock;
    rawlhf *cuts;
    size_t ncuts, cap;
} pbuild;

static void pbuild_free(pbuild *b)
{
    if (b->has_stock)
        mg_csg_free(b->stock.prof);
    for (size_t k = 0; k < b->ncuts; k++)
        mg_csg_free(b->cuts[k].prof);
    free(b->cuts);
    memset(b, 0, sizeof *b);
}

/* Place a sketch given on plane (o, n) in part coordinates, then move it by T. */
static mg_status place_lhf(jctx *c, size_t i, mg_vec3 o, mg_vec3 n, double h, mg_csg *prof,
                           const mg_xform *T, rawlhf *out)
{
    mg_error e;
    mg_error_clear(&e);
    mg_frame f0;
    if (mg_frame_from_normal(o, n, &f0, &e) != MG_OK) {
        mg_csg_free(prof);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: plane: %s", c->nodes[i].type, e.msg);
    }
    mg_vec3 ow = mg_xform_apply(T, o), nw = rot_apply(T->rot, f0.n);
    if (mg_frame_from_normal(ow, nw, &out->f, &e) != MG_OK) {
        mg_csg_free(prof);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: plane: %s", c->nodes[i].type, e.msg);
    }
    /* The rotated sketch axis Ru0 against the u derived from the rotated normal. */
    mg_vec3 ru = rot_apply(T->rot, f0.u);
    double th = atan2(dot3(cross3(out->f.u, ru), out->f.n), dot3(out->f.u, ru));
    if (prof && fabs(th) > 1e-15) {
        double A[2][2] = {{cos(th), -sin(th)}, {sin(th), cos(th)}};
        mg_status s = xform2(c, i, prof, A, (mg_vec2){0, 0});
        if (s != MG_OK) {
            mg_csg_free(prof);
            return s;
        }
    }
    out->node = i;
    out->h = h;
    out->prof = prof;
    return MG_OK;
}

static mg_status eval_lhf(jctx *c, size_t i, const mg_xform *T, rawlhf *out)
{
    mg_status s;
    if (is(c, i, "Box3D") || is(c, i, "Cuboid3D")) {
        /* Half-extents (current geolipi); as an LHF on +Z: u = -Y, v = +X. */
        jval hs;
        if ((s = get_num(c, i, "size", NULL, 3, &hs)) != MG_OK)
            return s;
        if (!(hs.v[0] > 0 && hs.v[1] > 0 && hs.v[2] > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: size must be positive", c->nodes[i].type);
        double hx = hs.v[0] * c->unit, hy = hs.v[1] * c->unit, hz = hs.v[2] * c->unit;
        mg_vertex v[4] = {{-hy, -hx, 0}, {hy, -hx, 0}, {hy, hx, 0}, {-hy, hx, 0}};
        mg_csg *prof = mg_csg_new_loop(v, 4);
        if (!prof)
            return oom(c);
        return place_lhf(c, i, (mg_vec3){0, 0, -hz}, (mg_vec3){0, 0, 1}, 2 * hz, prof, T, out);
    }
    size_t ip, ia;
    if ((s = get_input(c, i, "plane", NULL, &ip)) != MG_OK ||
        (s = get_input(c, i, "apply_height", NULL, &ia)) != MG_OK)
        return s;
    if (!is(c, ip, "PlaneV23D"))
        return is_known(c->nodes[ip].type)
                   ? NFAIL(c, i, MG_ERR_INPUT, "LinkedHeightField3D: input 'plane' must be a "
                           "Plane3D/PlaneV23D node, not %s", c->nodes[ip].type)
                   : bad_type(c, ip, "a plane");
    if (!is(c, ia, "ApplyHeight"))
        return is_known(c->nodes[ia].type)
                   ? NFAIL(c, i, MG_ERR_INPUT, "LinkedHeightField3D: input 'apply_height' must be "
                           "an ApplyHeight node, not %s", c->nodes[ia].type)
                   : bad_type(c, ia, "an ApplyHeight");
    jval o, n;
    double h;
    if ((s = enter(c, ip)) != MG_OK)
        return s;
    s = get_num(c, ip, "origin", NULL, 3, &o);
    if (s == MG_OK)
        s = get_num(c, ip, "normal", NULL, 3, &n);
    leave(c, ip);
    if (s != MG_OK)
        return s;
    if ((s = enter(c, ia)) != MG_OK)
        return s;
    s = get_scalar(c, ia, "height", NULL, &h);
    if (s == MG_OK && !(h > 0))
        s = NFAIL(c, ia, MG_ERR_INPUT, "ApplyHeight: height must be > 0, got %g (a MiGumi extrusion "
                  "with height <= 0 is empty)", h);
    size_t ie = 0;
    if (s == MG_OK)
        s = get_input(c, ia, "expr", NULL, &ie);
    mg_csg *prof = NULL;
    if (s == MG_OK)
        s = eval2d(c, ie, &prof);
    leave(c, ia);
    if (s != MG_OK)
        return s;
    double u = c->unit;
    return place_lhf(c, i, (mg_vec3){o.v[0] * u, o.v[1] * u, o.v[2] * u},
                     (mg_vec3){n.v[0], n.v[1], n.v[2]}, h * u, prof, T, out);
}

/* Geometry wrappers: pass-throughs and transforms. Returns true (and the child and the
 * composed transform) for a wrapper node. */
static mg_status unwrap3(jctx *c, size_t i, mg_xform *T, size_t *kid, bool *wrapped)
{
    *wrapped = false;
    mg_status s;
    if (is(c, i, "SetMaterial") || is(c, i, "MarkerNode")) {
        *wrapped = true;
        return get_input(c, i, "expr", NULL, kid);
    }
    if (is(c, i, "Translate3D") || is(c, i, "EulerRotate3D")) {
        *wrapped = true;
        jval p;
        bool tr = is(c, i, "Translate3D");
        if ((s = get_num(c, i, tr ? "offset" : "angles", "param", 3, &p)) != MG_OK)
            return s;
        mg_xform a;
        if (tr) {
            a = mg_xform_identity();
            a.t = (mg_vec3){p.v[0] * c->unit, p.v[1] * c->unit, p.v[2] * c->unit};
        } else {
            a = euler_shape(p.v[0], p.v[1], p.v[2]);
        }
        *T = mg_xform_compose(T, &a);
        return get_input(c, i, "expr", NULL, kid);
    }
    return MG_OK;
}

/* a node eval_lhf reads: an extrusion or a box */
static bool is_extrusion(const jctx *c, size_t i)
{
    return is(c, i, "LinkedHeightField3D") || is(c, i, "Box3D") || is(c, i, "Cuboid3D");
}

static mg_status walk_cuts(jctx *c, size_t i, mg_xform T, pbuild *b)
{
    mg_status s = enter(c, i);
    if (s != MG_OK)
        return s;
    size_t kid;
    bool wrapped;
    s = unwrap3(c, i, &T, &kid, &wrapped);
    if (s == MG_OK && wrapped) {
        s = walk_cuts(c, kid, T, b);
    } else if (s == MG_OK && is_extrusion(c, i)) {
        if (b->ncuts == b->cap) {
            size_t nc = b->cap ? 2 * b->cap : 4;
            rawlhf *nn = realloc(b->cuts, nc * sizeof *nn);
            if (!nn) {
                leave(c, i);
                return oom(c);
            }
            b->cuts = nn;
            b->cap = nc;
        }
        s = eval_lhf(c, i, &T, &b->cuts[b->ncuts]);
        if (s == MG_OK)
            b->ncuts++;
    } else if (s == MG_OK && is(c, i, "Union")) {
        size_t seen = 0;
        for (size_t k = 0; k < c->nodes[i].nin && s == MG_OK; k++) {
            const jconn *e = &c->conns[c->nodes[i].in[k]];
            if (strcmp(e->input, "expr") == 0) {
                seen++;
                s = walk_cuts(c, e->src, T, b);
            }
        }
        if (s == MG_OK && !seen)
            s = NFAIL(c, i, MG_ERR_INPUT, "Union: no inputs connected to 'expr'");
    } else if (s == MG_OK) {
        s = bad_type(c, i, "a cut (expected LinkedHeightField3D extrusions, or a Union of them)");
    }
    leave(c, i);
    return s;
}

static mg_status walk_solid(jctx *c, size_t i, mg_xform T, pbuild *b)
{
    mg_status s = enter(c, i);
    if (s != MG_OK)
        return s;
    size_t kid;
    bool wrapped;
    s = unwrap3(c, i, &T, &kid, &wrapped);
    if (s == MG_OK && wrapped) {
        s = walk_solid(c, kid, T, b);
    } else if (s == MG_OK && is_extrusion(c, i)) {
        s = eval_lhf(c, i, &T, &b->stock);
        if (s == MG_OK)
            b->has_stock = true;
    } else if (s == MG_OK && is(c, i, "Difference")) {
        size_t ia, ib;
        s = get_input(c, i, "expr_0", "expr1", &ia);
        if (s == MG_OK)
            s = get_input(c, i, "expr_1", "expr2", &ib);
        if (s == MG_OK)
            s = walk_solid(c, ia, T, b);
        if (s == MG_OK)
            s = walk_cuts(c, ib, T, b);
    } else if (s == MG_OK) {
        s = bad_type(c, i, "a part solid (expected a LinkedHeightField3D stock, or Difference(stock, "
                           "cuts))");
    }
    leave(c, i);
    return s;
}

static bool axis_aligned(mg_vec3 n)
{
    int zeros = (fabs(n.x) <= 1e-12) + (fabs(n.y) <= 1e-12) + (fabs(n.z) <= 1e-12);
    return zeros == 2;
}

/* An axis-aligned rectangle: 4 straight edges, every vertex a corner of the bbox, each
 * edge changing exactly one coordinate (within 1e-9 of the size, so that a rectangle
 * turned by a multiple of 90 degrees still counts). */
static bool is_rect(const mg_csg *p, double *x0, double *y0, double *x1, double *y1)
{
    if (!p || p->kind != MG_CSG_LOOP || p->loop.n != 4)
        return false;
    const mg_vertex *v = p->loop.v;
    double ax = v[0].x, bx = v[0].x, ay = v[0].y, by = v[0].y;
    for (int k = 0; k < 4; k++) {
        if (v[k].bulge != 0.0)
            return false;
        ax = fmin(ax, v[k].x);
        bx = fmax(bx, v[k].x);
        ay = fmin(ay, v[k].y);
        by = fmax(by, v[k].y);
    }
    if (!(ax < bx && ay < by))
        return false;
    double tol = 1e-9 * fmax(fmax(bx - ax, by - ay), fmax(fmax(fabs(ax), fabs(bx)), fmax(fabs(ay), fabs(by))));
#define NEAR(a, b) (fabs((a) - (b)) <= tol)
    for (int k = 0; k < 4; k++) {
        const mg_vertex *a = &v[k], *b = &v[(k + 1) % 4];
        if ((!NEAR(a->x, ax) && !NEAR(a->x, bx)) || (!NEAR(a->y, ay) && !NEAR(a->y, by)))
            return false;
        if (NEAR(a->x, b->x) == NEAR(a->y, b->y))
            return false;
    }
#undef NEAR
    *x0 = ax;
    *y0 = ay;
    *x1 = bx;
    *y1 = by;
    return true;
}

static bool is_circle(const mg_csg *p, double *cx, double *cy, double *r)
{
    if (!p || p->kind != MG_CSG_LOOP || p->loop.n != 2)
        return false;
    const mg_vertex *v = p->loop.v;
    if (fabs(v[0].bulge) != 1.0 || v[1].bulge != v[0].bulge)
        return false;
    *cx = 0.5 * (v[0].x + v[1].x);
    *cy = 0.5 * (v[0].y + v[1].y);
    *r = 0.5 * hypot(v[1].x - v[0].x, v[1].y - v[0].y);
    return *r > 0;
}

static mg_status make_stock(jctx *c, const char *part, rawlhf *r, mg_stock *s)
{
    memset(s, 0, sizeof *s);
    if (r->prof && r->prof->kind == MG_CSG_COMPLEMENT && r->prof->nkids == 1) {
        mg_warn(c->warn, "node %s: part '%s': dropped the Complement at the root of the stock "
                "sketch (it would make the solid unbounded; a polyset-conversion artefact)",
                c->nodes[r->node].id, part);
        mg_csg *k = r->prof->kids[0];
        r->prof->nkids = 0;
        mg_csg_free(r->prof);
        r->prof = k;
    }
    if (!r->prof)
        return NFAIL(c, r->node, MG_ERR_INPUT, "part '%s': the stock sketch is empty", part);
    double x0, y0, x1, y1, cx, cy, rad;
    if (axis_aligned(r->f.n) && is_rect(r->prof, &x0, &y0, &x1, &y1)) {
        s->kind = MG_STOCK_BOX;
        s->min = (mg_vec3){INFINITY, INFINITY, INFINITY};
        s->max = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
        for (int k = 0; k < 8; k++) {
            mg_vec3 p = mg_frame_to_world(&r->f, (k & 1) ? x1 : x0, (k & 2) ? y1 : y0, (k & 4) ? r->h : 0);
            s->min = (mg_vec3){fmin(s->min.x, p.x), fmin(s->min.y, p.y), fmin(s->min.z, p.z)};
            s->max = (mg_vec3){fmax(s->max.x, p.x), fmax(s->max.y, p.y), fmax(s->max.z, p.z)};
        }
        mg_csg_free(r->prof);
    } else if (is_circle(r->prof, &cx, &cy, &rad)) {
        s->kind = MG_STOCK_CYLINDER;
        s->base = mg_frame_to_world(&r->f, cx, cy, 0);
        s->axis = r->f.n;
        s->radius = rad;
        s->length = r->h;
        if (mg_frame_from_normal(s->base, s->axis, &s->frame, NULL) != MG_OK)
            s->frame = r->f;
        mg_csg_free(r->prof);
    } else {
        s->kind = MG_STOCK_EXTRUDE;
        s->frame = r->f;
        s->height = r->h;
        s->profile = r->prof;
    }
    r->prof = NULL;
    return MG_OK;
}

static void cut_extras(jctx *c, size_t node, const char **name, double *radius, double *depth)
{
    *name = NULL;
    *radius = NAN;
    *depth = NAN;
    json_t *e = json_object_get(c->extra_cuts, c->nodes[node].id);
    if (!json_is_object(e))
        return;
    json_t *n = json_object_get(e, "name"), *r = json_object_get(e, "radius_mm");
    json_t *d = json_object_get(e, "depth_mm");
    if (json_is_string(n))
        *name = json_string_value(n);
    if (json_is_number(r) && isfinite(json_number_value(r)) && json_number_value(r) >= 0)
        *radius = json_number_value(r);
    if (json_is_number(d) && isfinite(json_number_value(d)) && json_number_value(d) >= 0)
        *depth = json_number_value(d);
}

static bool ident_ok(const char *s)
{
    if (!s || !*s || (*s >= '0' && *s <= '9'))
        return false;
    for (; *s; s++)
        if (!((*s >= 'A' && *s <= 'Z') || (*s >= 'a' && *s <= 'z') || (*s >= '0' && *s <= '9') || *s == '_'))
            return false;
    return true;
}

static mg_status make_cut(jctx *c, const char *part, mg_part *P, rawlhf *r, size_t index, mg_cut *cut)
{
    memset(cut, 0, sizeof *cut);
    cut->radius = NAN;
    mg_vec3 n = r->f.n;
    double smin, smax;
    mg_jx_stock_extent(&P->stock, n, &smin, &smax);
    double po = dot3(r->f.origin, n), pe = po + r->h;
    double eps = 1e-7 + 1e-12 * (fabs(smin) + fabs(smax));
    cut->depth = r->h;
    cut->frame = r->f;
    if (!(pe >= smax - eps) && po <= smin + eps) {
        /* Case B: open toward -n' (the plane origin side). */
        cut->frame.n = (mg_vec3){-n.x, -n.y, -n.z};
        cut->frame.u = (mg_vec3){-r->f.u.x, -r->f.u.y, -r->f.u.z};
        double A[2][2] = {{-1, 0}, {0, 1}};
        mg_status s = xform2(c, r->node, r->prof, A, (mg_vec2){0, 0});
        if (s != MG_OK)
            return s;
    } else {
        /* Case A: open toward +n' (the far end); case C warns. */
        cut->frame.origin = (mg_vec3){r->f.origin.x + r->h * n.x, r->f.origin.y + r->h * n.y,
                                      r->f.origin.z + r->h * n.z};
        if (!(pe >= smax - eps))
            mg_warn(c->warn, "node %s: part '%s': cut lies inside the stock at both ends (a blind "
                    "internal pocket no 3-axis bit reaches); imported as open toward +normal",
                    c->nodes[r->node].id, part);
    }
    const char *xname;
    double xdepth;
    cut_extras(c, r->node, &xname, &cut->radius, &xdepth);
    if (cut->frame.n.x == n.x && cut->frame.n.y == n.y && cut->frame.n.z == n.z && xdepth <= r->h) {
        /* Exported from a cut whose plane lies inside the stock: restore that plane (the
         * semi-infinite cut above it is the same solid inside the stock). */
        cut->depth = xdepth;
        cut->frame.origin = (mg_vec3){r->f.origin.x + xdepth * n.x, r->f.origin.y + xdepth * n.y,
                                      r->f.origin.z + xdepth * n.z};
    }
    char buf[64];
    const char *name = xname;
    bool dup = false;
    if (name)
        for (size_t k = 0; k < P->ncuts; k++)
            dup |= strcmp(P->cuts[k].name, name) == 0;
    if (!name || !ident_ok(name) || dup) {
        snprintf(buf, sizeof buf, "cut%zu", index + 1);
        for (size_t tries = 0;; tries++) {
            bool taken = false;
            for (size_t k = 0; k < P->ncuts; k++)
                taken |= strcmp(P->cuts[k].name, buf) == 0;
            if (!taken)
                break;
            snprintf(buf, sizeof buf, "cut%zu_%zu", index + 1, tries + 2);
        }
        name = buf;
    }
    cut->name = mg_strdup(name);
    if (!cut->name)
        return oom(c);
    cut->profile = r->prof;
    r->prof = NULL;
    return MG_OK;
}

/* ---- parts ---- */

static char *sanitize_name(const char *s)
{
    size_t n = strlen(s);
    char *d = malloc(n + 2);
    if (!d)
        return NULL;
    size_t o = 0;
    if (n == 0 || (s[0] >= '0' && s[0] <= '9'))
        d[o++] = '_';
    for (size_t k = 0; k < n; k++) {
        char ch = s[k];
        bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
        d[o++] = ok ? ch : '_';
    }
    d[o] = '\0';
    return d;
}

typedef struct jpart {
    char *json_name; /* as in the file */
    mg_part part;
} jpart;

static void part_free(mg_part *p)
{
    free(p->name);
    mg_csg_free(p->stock.profile);
    for (size_t k = 0; k < p->ncuts; k++) {
        free(p->cuts[k].name);
        mg_csg_free(p->cuts[k].profile);
    }
    free(p->cuts);
    memset(p, 0, sizeof *p);
}

static mg_status build_part(jctx *c, size_t i, const char *name, mg_part *P)
{
    memset(P, 0, sizeof *P);
    size_t e;
    mg_status s = get_input(c, i, "expr", NULL, &e);
    if (s != MG_OK)
        return s;
    pbuild b;
    memset(&b, 0, sizeof b);
    s = enter(c, i);
    if (s != MG_OK)
        return s;
    s = walk_solid(c, e, mg_xform_identity(), &b);
    leave(c, i);
    if (s != MG_OK) {
        pbuild_free(&b);
        return s;
    }
    s = make_stock(c, name, &b.stock, &P->stock);
    if (s != MG_OK) {
        pbuild_free(&b);
        return s;
    }
    P->cuts = calloc(b.ncuts ? b.ncuts : 1, sizeof *P->cuts);
    if (!P->cuts) {
        pbuild_free(&b);
        part_free(P);
        return oom(c);
    }
    for (size_t k = 0; k < b.ncuts; k++) {
        if (!b.cuts[k].prof) {
            mg_warn(c->warn, "node %s: part '%s': cut sketch is empty; cut skipped",
                    c->nodes[b.cuts[k].node].id, name);
            continue;
        }
        s = make_cut(c, name, P, &b.cuts[k], P->ncuts, &P->cuts[P->ncuts]);
        if (s != MG_OK) {
            pbuild_free(&b);
            part_free(P);
            return s;
        }
        P->ncuts++;
    }
    pbuild_free(&b);
    return MG_OK;
}

/* ---- states ---- */

typedef struct jplace {
    const char *name;
    size_t node; /* the NamedGeometry */
    mg_xform x;  /* assembled -> world */
} jplace;

typedef struct jstate {
    double key;
    size_t node;
    jplace *pl;
    size_t n, cap;
} jstate;

static mg_xform xform_inverse(const mg_xform *W)
{
    mg_xform r;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            r.rot[a][b] = W->rot[b][a];
    mg_vec3 t = rot_apply(r.rot, W->t);
    r.t = (mg_vec3){-t.x, -t.y, -t.z};
    return r;
}

static mg_status walk_state(jctx *c, size_t i, mg_xform W, jstate *st)
{
    mg_status s = enter(c, i);
    if (s != MG_OK)
        return s;
    if (is(c, i, "Union")) {
        for (size_t k = 0; k < c->nodes[i].nin && s == MG_OK; k++) {
            const jconn *e = &c->conns[c->nodes[i].in[k]];
            if (strcmp(e->input, "expr") == 0)
                s = walk_state(c, e->src, W, st);
        }
    } else if (is(c, i, "Translate3D") || is(c, i, "EulerRotate3D")) {
        bool tr = is(c, i, "Translate3D");
        jval p;
        size_t kid = 0;
        s = get_num(c, i, tr ? "offset" : "angles", "param", 3, &p);
        if (s == MG_OK)
            s = get_input(c, i, "expr", NULL, &kid);
        if (s == MG_OK) {
            mg_xform a;
            if (tr) { /* A = [I | +t] */
                a = mg_xform_identity();
                a.t = (mg_vec3){p.v[0] * c->unit, p.v[1] * c->unit, p.v[2] * c->unit};
            } else { /* A = [Rz(-rz) Ry(-ry) Rx(-rx) | 0], the transpose of the shape rotation */
                mg_xform r = euler_shape(p.v[0], p.v[1], p.v[2]);
                a = xform_inverse(&r);
            }
            W = mg_xform_compose(&W, &a); /* W = A1 A2 ... Ak, outermost first */
            s = walk_state(c, kid, W, st);
        }
    } else if (is(c, i, "NamedGeometry")) {
        const char *name;
        s = get_str(c, i, "name", &name);
        if (s == MG_OK) {
            if (st->n == st->cap) {
                size_t nc = st->cap ? 2 * st->cap : 4;
                jplace *np = realloc(st->pl, nc * sizeof *np);
                if (!np) {
                    leave(c, i);
                    return oom(c);
                }
                st->pl = np;
                st->cap = nc;
            }
            st->pl[st->n++] = (jplace){name, i, xform_inverse(&W)};
        }
    } else {
        s = is_known(c->nodes[i].type)
                ? NFAIL(c, i, MG_ERR_INPUT, "node type '%s' is not allowed in a RegisterState tree "
                        "(only Union, Translate3D, EulerRotate3D, NamedGeometry)", c->nodes[i].type)
                : bad_type(c, i, "a placement");
    }
    leave(c, i);
    return s;
}

/* ---- loading the graph ---- */

typedef struct idrec {
    const char *id;
    size_t idx;
} idrec;

static int idrec_cmp(const void *a, const void *b)
{
    return strcmp(((const idrec *)a)->id, ((const idrec *)b)->id);
}

static long lookup_id(const idrec *ids, size_t n, const char *id)
{
    idrec key = {id, 0};
    const idrec *r = bsearch(&key, ids, n, sizeof *ids, idrec_cmp);
    return r ? (long)r->idx : -1;
}

static const char *renamed_type(const char *t)
{
    return strcmp(t, "Plane3D") == 0 ? "PlaneV23D" : t;
}

static mg_status load_module(jctx *c, json_t *mod, idrec **ids_out)
{
    const char *f = c->file;
    json_t *nodes = json_object_get(mod, "nodes"), *conns = json_object_get(mod, "connections");
    if (!json_is_array(nodes))
        return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0, "module has no 'nodes' array");
    if (conns && !json_is_array(conns))
        return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0, "module 'connections' is not an array");
    size_t nn = json_array_size(nodes), nc = json_array_size(conns);
    c->nodes = calloc(nn ? nn : 1, sizeof *c->nodes);
    c->conns = calloc(nc ? nc : 1, sizeof *c->conns);
    idrec *ids = calloc(nn ? nn : 1, sizeof *ids);
    *ids_out = ids;
    if (!c->nodes || !c->conns || !ids)
        return oom(c);
    for (size_t k = 0; k < nn; k++) {
        json_t *n = json_array_get(nodes, k);
        json_t *id = json_object_get(n, "id"), *name = json_object_get(n, "name"),
               *data = json_object_get(n, "data");
        if (!json_is_object(n) || !json_is_string(id))
            return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0, "node %zu has no string 'id'", k);
        if (!json_is_string(name))
            return mg_fail_node(c->err, MG_ERR_INPUT, f, json_string_value(id), "node has no type ('name')");
        if (data && !json_is_object(data))
            return mg_fail_node(c->err, MG_ERR_INPUT, f, json_string_value(id), "node 'data' is not an object");
        c->nodes[k].id = json_string_value(id);
        c->nodes[k].type = renamed_type(json_string_value(name));
        c->nodes[k].data = data;
        ids[k] = (idrec){c->nodes[k].id, k};
    }
    c->nnodes = nn;
    qsort(ids, nn, sizeof *ids, idrec_cmp);
    for (size_t k = 1; k < nn; k++)
        if (strcmp(ids[k - 1].id, ids[k].id) == 0)
            return mg_fail_node(c->err, MG_ERR_INPUT, f, ids[k].id, "duplicate node id");
    for (size_t k = 0; k < nc; k++) {
        json_t *e = json_array_get(conns, k);
        json_t *src = json_object_get(e, "source"), *dst = json_object_get(e, "target"),
               *so = json_object_get(e, "sourceOutput"), *ti = json_object_get(e, "targetInput");
        if (!json_is_string(src) || !json_is_string(dst) || !json_is_string(ti) || (so && !json_is_string(so)))
            return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0,
                           "connection %zu needs string 'source', 'target' and 'targetInput'", k);
        long a = lookup_id(ids, nn, json_string_value(src)), b = lookup_id(ids, nn, json_string_value(dst));
        if (a < 0 || b < 0)
            return mg_fail_node(c->err, MG_ERR_INPUT, f, json_string_value(a < 0 ? src : dst),
                                "connection %zu refers to a node that does not exist", k);
        c->conns[k] = (jconn){(size_t)a, (size_t)b, so ? json_string_value(so) : "expr", json_string_value(ti)};
        c->nodes[a].has_out = true;
        c->nodes[b].nin++;
    }
    c->nconns = nc;
    for (size_t k = 0; k < nn; k++) {
        c->nodes[k].in = calloc(c->nodes[k].nin ? c->nodes[k].nin : 1, sizeof(size_t));
        if (!c->nodes[k].in)
            return oom(c);
        c->nodes[k].nin = 0;
    }
    for (size_t k = 0; k < nc; k++) {
        jnode *d = &c->nodes[c->conns[k].dst];
        d->in[d->nin++] = k;
    }
    return MG_OK;
}

static json_t *pick_module(jctx *c, json_t *root, const char **mname)
{
    json_t *ml = json_object_get(root, "moduleList");
    if (!ml)
        ml = json_object_get(json_object_get(root, "graph"), "moduleList");
    if (json_is_array(ml)) {
        size_t n = json_array_size(ml);
        if (n == 0)
            return NULL;
        size_t pick = 0;
        if (n > 1)
            for (size_t k = 0; k < n; k++) {
                json_t *nm = json_object_get(json_array_get(ml, k), "name");
                if (json_is_string(nm) && strcmp(json_string_value(nm), "migumi") == 0) {
                    pick = k;
                    break;
                }
            }
        json_t *nm = json_object_get(json_array_get(ml, pick), "name");
        *mname = json_is_string(nm) ? json_string_value(nm) : "module_0";
        if (n > 1)
            mg_warn(c->warn, "%zu modules; using '%s'", n, *mname);
        return json_array_get(ml, pick);
    }
    if (!json_is_object(ml) || json_object_size(ml) == 0)
        return NULL;
    json_t *m = json_object_get(ml, "migumi");
    if (m && json_object_size(ml) > 1) {
        *mname = "migumi";
    } else {
        /* The first key in file order (jansson keeps insertion order when iterating). */
        void *it = json_object_iter(ml);
        *mname = json_object_iter_key(it);
        m = json_object_iter_value(it);
    }
    if (json_object_size(ml) > 1)
        mg_warn(c->warn, "%zu modules; using '%s'", json_object_size(ml), *mname);
    return m;
}

static char *extra_str(json_t *o, const char *k)
{
    json_t *v = json_object_get(o, k);
    return json_is_string(v) ? mg_strdup(json_string_value(v)) : NULL;
}

static void apply_extras(jctx *c, json_t *x, mg_joint *j)
{
    if (!json_is_object(x))
        return;
    json_t *u = json_object_get(x, MG_JX_UNIT);
    if (json_is_number(u) && fabs(json_number_value(u) - c->unit) > 1e-12 * c->unit)
        mg_warn(c->warn, "the file was exported with 1 unit = %g mm; importing with %g mm",
                json_number_value(u), c->unit);
    json_t *m = json_object_get(x, MG_JX_JOINT);
    if (json_is_object(m)) {
        j->meta.name = extra_str(m, "name");
        j->meta.japanese = extra_str(m, "japanese");
        j->meta.family = extra_str(m, "family");
        const char *fam = j->meta.family;
        if (fam && strcmp(fam, "splice") && strcmp(fam, "corner") && strcmp(fam, "cross") && strcmp(fam, "other")) {
            mg_warn(c->warn, "x-migumi: unknown joint family '%s' ignored (splice, corner, cross, other)", fam);
            free(j->meta.family);
            j->meta.family = NULL;
        }
        j->meta.source = extra_str(m, "source");
        j->meta.description = extra_str(m, "description");
    }
    json_t *tr = json_object_get(x, MG_JX_TOOL);
    if (json_is_number(tr) && json_number_value(tr) > 0 && isfinite(json_number_value(tr)))
        j->tool_radius = json_number_value(tr);
    j->units_inch = json_is_true(json_object_get(x, MG_JX_INCH));
    json_t *ps = json_object_get(x, MG_JX_PARAMS);
    size_t np = json_array_size(ps);
    if (np) {
        j->params = calloc(np, sizeof *j->params);
        for (size_t k = 0; j->params && k < np; k++) {
            json_t *p = json_array_get(ps, k);
            json_t *nm = json_object_get(p, "name"), *v = json_object_get(p, "value");
            if (!json_is_string(nm) || !json_is_number(v))
                continue;
            char *s = mg_strdup(json_string_value(nm));
            if (!s)
                continue;
            j->params[j->nparams].name = s;
            j->params[j->nparams].value = json_number_value(v);
            j->params[j->nparams].overridden = json_is_true(json_object_get(p, "overridden"));
            j->nparams++;
        }
    }
    json_t *cuts = json_object_get(x, MG_JX_CUTS);
    c->extra_cuts = json_is_object(cuts) ? cuts : NULL;
    json_t *morph = json_object_get(x, MG_JX_MORPH);
    c->extra_morph = json_is_object(morph) ? morph : NULL;
}

static int state_cmp(const void *a, const void *b)
{
    const jstate *x = a, *y = b;
    if (x->key < y->key)
        return -1;
    if (x->key > y->key)
        return 1;
    return x->node < y->node ? -1 : x->node > y->node;
}

static mg_status build_states(jctx *c, mg_joint *j, const jpart *parts)
{
    mg_status s = MG_OK;
    jstate *st = NULL;
    size_t ns = 0;
    for (size_t i = 0; i < c->nnodes; i++)
        if (is(c, i, "RegisterState") && !c->nodes[i].has_out)
            ns++;
    if (ns == 0) {
        mg_warn(c->warn, "no RegisterState: MiGumi would draw none of the parts");
        return MG_OK;
    }
    st = calloc(ns, sizeof *st);
    if (!st)
        return oom(c);
    size_t k = 0;
    for (size_t i = 0; i < c->nnodes && s == MG_OK; i++) {
        if (!is(c, i, "RegisterState") || c->nodes[i].has_out)
            continue;
        jstate *x = &st[k++];
        x->node = i;
        size_t e = 0;
        s = get_scalar(c, i, "state", NULL, &x->key);
        if (s == MG_OK)
            s = get_input(c, i, "expr", NULL, &e);
        if (s == MG_OK && (s = enter(c, i)) == MG_OK) {
            s = walk_state(c, e, mg_xform_identity(), x);
            leave(c, i);
        }
        for (size_t p = 0; s == MG_OK && p < x->n; p++) {
            bool found = false;
            for (size_t q = 0; q < j->nparts; q++)
                found |= strcmp(parts[q].json_name, x->pl[p].name) == 0;
            if (!found)
                s = NFAIL(c, x->pl[p].node, MG_ERR_INPUT, "NamedGeometry: no part named '%s'", x->pl[p].name);
        }
    }
    if (s == MG_OK) {
        qsort(st, ns, sizeof *st, state_cmp);
        /* Duplicate keys: the later RegisterState (in nodes[] order) wins. */
        size_t w = 0;
        for (size_t r = 0; r < ns; r++) {
            if (w > 0 && st[w - 1].key == st[r].key) {
                mg_warn(c->warn, "node %s: state %g registered twice; the later one wins",
                        c->nodes[st[r].node].id, st[r].key);
                free(st[w - 1].pl);
                st[w - 1] = st[r];
            } else {
                st[w++] = st[r];
            }
        }
        ns = w;
        size_t a = 0; /* the assembled state: 0 if present, else the smallest key */
        for (size_t r = 0; r < ns; r++)
            if (st[r].key == 0.0)
                a = r;
        for (size_t p = 0; p < st[a].n; p++)
            if (!mg_xform_is_identity(&st[a].pl[p].x, 1e-9))
                mg_warn(c->warn, "node %s: part '%s' is not in identity placement in the assembled "
                        "state %g; placement ignored", c->nodes[st[a].pl[p].node].id, st[a].pl[p].name,
                        st[a].key);
        if (st[a].key != 0.0)
            mg_warn(c->warn, "no state 0; state %g is taken as the assembled state", st[a].key);
        j->states = calloc(ns, sizeof *j->states);
        if (!j->states)
            s = oom(c);
        for (size_t r = 0; r < ns && s == MG_OK; r++) {
            if (r == a)
                continue;
            if (!(st[r].key > 0))
                s = NFAIL(c, st[r].node, MG_ERR_UNSUPPORTED, "state %g: keys below the assembled "
                          "state 0 are not supported", st[r].key);
            if (s != MG_OK)
                break;
            mg_state *m = &j->states[j->nstates++];
            m->key = st[r].key;
            m->moves = calloc(st[r].n ? st[r].n : 1, sizeof *m->moves);
            if (!m->moves) {
                s = oom(c);
                break;
            }
            for (size_t p = 0; p < st[r].n; p++) {
                size_t q = 0;
                while (strcmp(parts[q].json_name, st[r].pl[p].name) != 0)
                    q++;
                if (mg_xform_is_identity(&st[r].pl[p].x, 1e-12))
                    continue;
                size_t dup = m->nmoves;
                for (size_t d = 0; d < m->nmoves; d++)
                    if (m->moves[d].part == q)
                        dup = d;
                if (dup < m->nmoves)
                    mg_warn(c->warn, "state %g shows part '%s' twice; the later one wins", m->key,
                            st[r].pl[p].name);
                else
                    m->nmoves++;
                m->moves[dup] = (mg_placement){q, st[r].pl[p].x};
            }
        }
        /* Parts never shown. */
        for (size_t q = 0; q < j->nparts && s == MG_OK; q++) {
            bool shown = false;
            for (size_t r = 0; r < ns; r++)
                for (size_t p = 0; p < st[r].n; p++)
                    shown |= strcmp(st[r].pl[p].name, parts[q].json_name) == 0;
            if (!shown)
                mg_warn(c->warn, "part '%s' is in no RegisterState (MiGumi would not draw it)",
                        parts[q].json_name);
        }
    }
    for (size_t r = 0; r < ns; r++)
        free(st[r].pl);
    free(st);
    return s;
}

/* Line and column (1-based) of a JSON syntax error. jansson leaves the column at 0 or -1
 * for some errors (an empty file, a byte that is not UTF-8), so the column comes from the
 * byte position where it does not give one. */
static void json_error_where(const char *text, size_t len, const json_error_t *je, int *line, int *col)
{
    size_t pos = je->position > 0 ? (size_t)je->position : 0;
    if (pos > len)
        pos = len;
    int l = 1;
    size_t bol = 0;
    for (size_t i = 0; i < pos; i++)
        if (text[i] == '\n')
            l++, bol = i + 1;
    *line = je->line > 0 ? je->line : l;
    *col = je->column > 0 ? je->column : (int)(pos - bol) + (pos > bol && pos == len ? 0 : 1);
    if (*col < 1)
        *col = 1;
}

/* Every coordinate and length of the imported model within +-MG_MAX_LENGTH mm, the range
 * the .mxg reader accepts (so that an imported model can always be written and read). A
 * value that the unit conversion puts a rounding error past the limit is set to it. */
static bool in_range(double *v)
{
    if (fabs(*v) <= MG_MAX_LENGTH)
        return true;
    if (!(fabs(*v) <= MG_MAX_LENGTH * (1 + 1e-9)))
        return false;
    *v = copysign(MG_MAX_LENGTH, *v);
    return true;
}

static bool v3_in_range(mg_vec3 *v)
{
    return in_range(&v->x) && in_range(&v->y) && in_range(&v->z);
}

static bool csg_in_range(mg_csg *k)
{
    if (!k)
        return true;
    if (!in_range(&k->amount))
        return false;
    for (size_t i = 0; i < k->loop.n; i++)
        if (!in_range(&k->loop.v[i].x) || !in_range(&k->loop.v[i].y))
            return false;
    for (size_t i = 0; i < k->nkids; i++)
        if (!csg_in_range(k->kids[i]))
            return false;
    return true;
}

static mg_status check_ranges(jctx *c, mg_joint *j)
{
    for (size_t p = 0; p < j->nparts; p++) {
        mg_part *P = &j->parts[p];
        mg_stock *S = &P->stock;
        bool ok = v3_in_range(&S->min) && v3_in_range(&S->max) && v3_in_range(&S->base) &&
                  v3_in_range(&S->frame.origin) && in_range(&S->radius) && in_range(&S->length) &&
                  in_range(&S->height) && csg_in_range(S->profile);
        for (size_t k = 0; ok && k < P->ncuts; k++) {
            mg_cut *C = &P->cuts[k];
            ok = v3_in_range(&C->frame.origin) && in_range(&C->depth) &&
                 !(fabs(C->radius) > MG_MAX_RADIUS) && csg_in_range(C->profile);
        }
        if (!ok)
            return mg_fail(c->err, MG_ERR_INPUT, c->file, 0, 0,
                           "part '%s': a coordinate or length exceeds the limit of +-%.0f mm",
                           P->name ? P->name : "?", MG_MAX_LENGTH);
    }
    for (size_t s = 0; s < j->nstates; s++)
        for (size_t m = 0; m < j->states[s].nmoves; m++)
            if (!v3_in_range(&j->states[s].moves[m].x.t))
                return mg_fail(c->err, MG_ERR_INPUT, c->file, 0, 0,
                               "state %g: a move exceeds the limit of +-%.0f mm", j->states[s].key,
                               MG_MAX_LENGTH);
    return MG_OK;
}

mg_status mg_json_import(const char *text, size_t len, const char *filename,
                         const mg_json_options *opt, mg_joint **out, mg_warnings *warn, mg_error *err)
{
    *out = NULL;
    jctx c;
    memset(&c, 0, sizeof c);
    c.file = filename;
    c.unit = (opt && opt->unit_mm > 0 && isfinite(opt->unit_mm)) ? opt->unit_mm : 30.0;
    c.warn = warn;
    c.err = err;

    json_error_t je;
    json_t *root = json_loadb(text, len, 0, &je);
    if (!root) {
        int line = 1, col = 1;
        json_error_where(text, len, &je, &line, &col);
        return mg_fail(err, MG_ERR_INPUT, filename, line, col, "invalid JSON: %s", je.text);
    }
    mg_status s = MG_OK;
    idrec *ids = NULL;
    jpart *parts = NULL;
    size_t nparts = 0;
    mg_joint *j = mg_joint_new();
    const char *mname = NULL;
    json_t *mod = json_is_object(root) ? pick_module(&c, root, &mname) : NULL;
    if (!j)
        s = oom(&c);
    else if (!json_is_object(root))
        s = mg_fail(err, MG_ERR_INPUT, filename, 0, 0, "not a MiGumi project: the top level is not an object");
    else if (!json_is_object(mod))
        s = mg_fail(err, MG_ERR_INPUT, filename, 0, 0,
                    "not a MiGumi project: no module in 'moduleList' (or 'graph.moduleList')");
    if (s == MG_OK)
        s = load_module(&c, mod, &ids);
    if (s == MG_OK) {
        json_t *desc = json_object_get(root, "description"), *nm = json_object_get(root, "name");
        if (json_is_string(nm) && *json_string_value(nm))
            j->meta.name = mg_strdup(json_string_value(nm));
        if (json_is_string(desc) && *json_string_value(desc))
            j->meta.description = mg_strdup(json_string_value(desc));
        json_t *x = json_object_get(root, MG_JX_KEY);
        if (x) {
            free(j->meta.name);
            free(j->meta.description);
            j->meta.name = j->meta.description = NULL;
            apply_extras(&c, x, j);
        }
    }
    /* Parts, in nodes[] order; a later RegisterGeometry with the same name replaces the
     * earlier one in place. */
    size_t ngeo = 0;
    for (size_t i = 0; s == MG_OK && i < c.nnodes; i++)
        ngeo += is(&c, i, "RegisterGeometry") && !c.nodes[i].has_out;
    if (s == MG_OK && ngeo == 0)
        s = mg_fail(err, MG_ERR_INPUT, filename, 0, 0, "no RegisterGeometry root in module '%s'", mname);
    if (s == MG_OK && !(parts = calloc(ngeo, sizeof *parts)))
        s = oom(&c);
    for (size_t i = 0; s == MG_OK && i < c.nnodes; i++) {
        if (!is(&c, i, "RegisterGeometry") || c.nodes[i].has_out)
            continue;
        const char *name;
        if ((s = get_str(&c, i, "name", &name)) != MG_OK)
            break;
        mg_part P;
        if ((s = build_part(&c, i, name, &P)) != MG_OK)
            break;
        size_t slot = nparts;
        for (size_t q = 0; q < nparts; q++)
            if (strcmp(parts[q].json_name, name) == 0)
                slot = q;
        if (slot < nparts) {
            mg_warn(warn, "node %s: part '%s' registered twice; the later one wins", c.nodes[i].id, name);
            part_free(&parts[slot].part);
            free(parts[slot].json_name);
        } else {
            nparts++;
        }
        parts[slot].part = P;
        parts[slot].json_name = mg_strdup(name);
        if (!parts[slot].json_name)
            s = oom(&c);
    }
    if (s == MG_OK) {
        j->parts = calloc(nparts, sizeof *j->parts);
        if (!j->parts)
            s = oom(&c);
    }
    for (size_t q = 0; s == MG_OK && q < nparts; q++) {
        /* Model names must be identifiers (the .mxg writer needs them). */
        const char *jn = parts[q].json_name;
        char *nm = ident_ok(jn) ? mg_strdup(jn) : sanitize_name(jn);
        for (size_t tries = 2; nm && mg_joint_find_part(j, nm) >= 0; tries++) {
            char *base = sanitize_name(jn);
            size_t cap = strlen(base ? base : "") + 24;
            free(nm);
            nm = base ? malloc(cap) : NULL;
            if (nm)
                snprintf(nm, cap, "%s_%zu", base, tries);
            free(base);
        }
        if (!nm) {
            s = oom(&c);
            break;
        }
        if (strcmp(nm, jn) != 0)
            mg_warn(warn, "part '%s' renamed '%s' (part names must be identifiers)", jn, nm);
        j->parts[q] = parts[q].part;
        memset(&parts[q].part, 0, sizeof parts[q].part);
        j->parts[q].name = nm;
        j->nparts++;
    }
    if (s == MG_OK)
        s = build_states(&c, j, parts);
    if (s == MG_OK)
        s = check_ranges(&c, j);
    for (size_t q = 0; parts && q < nparts; q++) {
        part_free(&parts[q].part);
        free(parts[q].json_name);
    }
    free(parts);
    for (size_t k = 0; k < c.nnodes; k++)
        free(c.nodes[k].in);
    free(c.nodes);
    free(c.conns);
    free(ids);
    json_decref(root);
    if (s != MG_OK) {
        mg_joint_free(j);
        return s;
    }
    *out = j;
    return MG_OK;
}

mg_status mg_json_import_file(const char *path, const mg_json_options *opt, mg_joint **out,
                              mg_warnings *warn, mg_error *err)
{
    char *text;
    size_t len;
    *out = NULL;
    mg_status s = mg_read_file(path, &text, &len, err);
    if (s != MG_OK)
        return s;
    s = mg_json_import(text, len, path, opt, out, warn, err);
    free(text);
    return s;
}
