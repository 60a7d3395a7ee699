/* MXG shape built-ins: primitives lowered to loop leaves, booleans and morphology as
 * operator nodes, transforms baked into the leaves (mg_csg_transform). */
#include "parse.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MX_MAX_BULGE 1e6

typedef enum shape_id {
    S_RECT, S_CIRCLE, S_POLYGON, S_POLYARC, S_TRAPEZOID, S_UNION, S_INTERSECTION,
    S_DIFFERENCE, S_XOR, S_COMPLEMENT, S_TRANSLATE, S_ROTATE, S_MIRROR, S_SCALE, S_OFFSET,
    S_ERODE, S_DILATE, S_OPEN, S_CLOSE, S_COUNT
} shape_id;

const char *const mx_shape_fn_names[] = {
    "rect", "circle", "polygon", "polyarc", "trapezoid", "union", "intersection",
    "difference", "xor", "complement", "translate", "rotate", "mirror", "scale", "offset",
    "erode", "dilate", "open", "close"};
const size_t mx_shape_fn_count = S_COUNT;

static int shape_index(const char *name, size_t len)
{
    for (size_t i = 0; i < S_COUNT; i++)
        if (strlen(mx_shape_fn_names[i]) == len && memcmp(mx_shape_fn_names[i], name, len) == 0)
            return (int)i;
    return -1;
}

bool mx_is_shape_fn(const char *name, size_t len)
{
    return shape_index(name, len) >= 0;
}

/* Replace -0 by +0 in every leaf so that output never shows "-0". */
static void clean_zeros(mg_csg *c)
{
    for (size_t i = 0; i < c->loop.n; i++) {
        mg_vertex *v = &c->loop.v[i];
        if (v->x == 0.0)
            v->x = 0.0;
        if (v->y == 0.0)
            v->y = 0.0;
        if (v->bulge == 0.0)
            v->bulge = 0.0;
    }
    for (size_t i = 0; i < c->nkids; i++)
        clean_zeros(c->kids[i]);
}

static mg_status oom(mx_parser *p, const mx_args *a)
{
    return mg_fail(p->err, MG_ERR_NOMEM, p->file, a->line, a->col, "out of memory");
}

static mg_status missing(mx_parser *p, const mx_args *a, const char *name)
{
    return mx_fail(p, a->line, a->col, "%s() is missing argument '%s'", a->fname, name);
}

/* A loop leaf from vertices; checks that every coordinate is finite. */
static mg_status leaf(mx_parser *p, const mx_args *a, const mg_vertex *v, size_t n, mx_value *out)
{
    mg_status st = mx_charge(p, n, a->line, a->col);
    if (st != MG_OK)
        return st;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(v[i].x) || !isfinite(v[i].y) || !isfinite(v[i].bulge) ||
            !(fabs(v[i].x) <= MG_MAX_LENGTH) || !(fabs(v[i].y) <= MG_MAX_LENGTH))
            return mx_fail(p, a->line, a->col, "%s() coordinates exceed the limit of +-%.0f mm",
                           a->fname, MG_MAX_LENGTH);
    mg_csg *c = mg_csg_new_loop(v, n);
    if (!c)
        return oom(p, a);
    c->line = a->line;
    c->col = a->col;
    clean_zeros(c);
    memset(out, 0, sizeof *out);
    out->k = MX_SHAPE;
    out->shape = c;
    out->sdepth = 1;
    return MG_OK;
}

/* Depth of a new operator node over the given kids; fails past the limit. */
static mg_status node_depth(mx_parser *p, const mx_args *a, int kid_depth, int *out)
{
    if (kid_depth + 1 > MX_MAX_SHAPE_DEPTH)
        return mx_fail(p, a->line, a->col, "%s(): the shape is nested too deeply (more than %d levels)",
                       a->fname, MX_MAX_SHAPE_DEPTH);
    *out = kid_depth + 1;
    return MG_OK;
}

static void fmt_vec(char *buf, size_t cap, const double *v, int n)
{
    if (n == 2)
        snprintf(buf, cap, "[%g, %g]", v[0], v[1]);
    else
        snprintf(buf, cap, "[%g, %g, %g]", v[0], v[1], v[2]);
}

static mg_status do_rect(mx_parser *p, mx_args *a, mx_value *out)
{
    static const char *const names[] = {"size", "center", "min", "max"};
    mx_value *sl[4];
    mg_status s = mx_bind(p, a, names, 4, 2, sl);
    if (s != MG_OK)
        return s;
    double x0, y0, x1, y1;
    if (sl[2] || sl[3]) {
        if (sl[0] || sl[1])
            return mx_fail(p, a->line, a->col,
                           "rect() takes either size (and center) or min and max, not both");
        if (!sl[2])
            return missing(p, a, "min");
        if (!sl[3])
            return missing(p, a, "max");
        double mn[2], mx[2];
        if ((s = mx_want_vec(p, a, "min", sl[2], 2, mn)) != MG_OK ||
            (s = mx_want_vec(p, a, "max", sl[3], 2, mx)) != MG_OK)
            return s;
        if (!(mx[0] > mn[0]) || !(mx[1] > mn[1])) {
            char b0[64], b1[64];
            fmt_vec(b0, sizeof b0, mn, 2);
            fmt_vec(b1, sizeof b1, mx, 2);
            return mx_fail(p, sl[3]->line, sl[3]->col,
                           "rect() needs max > min in x and y, got min %s and max %s", b0, b1);
        }
        x0 = mn[0];
        y0 = mn[1];
        x1 = mx[0];
        y1 = mx[1];
    } else {
        if (!sl[0])
            return missing(p, a, "size");
        double sz[2], c[2] = {0, 0};
        if ((s = mx_want_vec(p, a, "size", sl[0], 2, sz)) != MG_OK)
            return s;
        if (sl[1] && (s = mx_want_vec(p, a, "center", sl[1], 2, c)) != MG_OK)
            return s;
        if (!(sz[0] > 0) || !(sz[1] > 0)) {
            char b0[64];
            fmt_vec(b0, sizeof b0, sz, 2);
            return mx_fail(p, sl[0]->line, sl[0]->col, "rect() size must be positive, got %s", b0);
        }
        x0 = c[0] - sz[0] / 2;
        x1 = c[0] + sz[0] / 2;
        y0 = c[1] - sz[1] / 2;
        y1 = c[1] + sz[1] / 2;
    }
    mg_vertex v[4] = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
    return leaf(p, a, v, 4, out);
}

static mg_status do_circle(mx_parser *p, mx_args *a, mx_value *out)
{
    static const char *const names[] = {"radius", "center"};
    mx_value *sl[2];
    mg_status s = mx_bind(p, a, names, 2, 2, sl);
    if (s != MG_OK)
        return s;
    if (!sl[0])
        return missing(p, a, "radius");
    double r, c[2] = {0, 0};
    if ((s = mx_want_num(p, a, "radius", sl[0], &r)) != MG_OK)
        return s;
    if (sl[1] && (s = mx_want_vec(p, a, "center", sl[1], 2, c)) != MG_OK)
        return s;
    if (!(r > 0))
        return mx_fail(p, sl[0]->line, sl[0]->col, "circle() radius must be positive, got %g", r);
    mg_vertex v[2] = {{c[0] - r, c[1], 1}, {c[0] + r, c[1], 1}};
    return leaf(p, a, v, 2, out);
}

static mg_status do_trapezoid(mx_parser *p, mx_args *a, mx_value *out)
{
    static const char *const names[] = {"bottom", "top", "height", "center"};
    mx_value *sl[4];
    mg_status s = mx_bind(p, a, names, 4, 4, sl);
    if (s != MG_OK)
        return s;
    double d[3], c[2] = {0, 0};
    for (int i = 0; i < 3; i++) {
        if (!sl[i])
            return missing(p, a, names[i]);
        if ((s = mx_want_num(p, a, names[i], sl[i], &d[i])) != MG_OK)
            return s;
        if (!(d[i] > 0))
            return mx_fail(p, sl[i]->line, sl[i]->col, "trapezoid() %s must be positive, got %g",
                           names[i], d[i]);
    }
    if (sl[3] && (s = mx_want_vec(p, a, "center", sl[3], 2, c)) != MG_OK)
        return s;
    double b = d[0], t = d[1], h = d[2];
    mg_vertex v[4] = {{c[0] - b / 2, c[1] - h / 2, 0},
                      {c[0] + b / 2, c[1] - h / 2, 0},
                      {c[0] + t / 2, c[1] + h / 2, 0},
                      {c[0] - t / 2, c[1] + h / 2, 0}};
    return leaf(p, a, v, 4, out);
}

/* Signed area of a vertex-bulge loop, arcs included, of the loop moved by -o and scaled
 * by 1/k (so that huge coordinates cannot overflow). */
static double loop_area(const mg_vertex *v, size_t n, mg_vec2 o, double k)
{
    double A = 0;
    for (size_t i = 0; i < n; i++) {
        mg_vertex p0 = v[i], p1 = v[(i + 1) % n];
        p0.x = p0.x / k - o.x / k;
        p0.y = p0.y / k - o.y / k;
        p1.x = p1.x / k - o.x / k;
        p1.y = p1.y / k - o.y / k;
        A += 0.5 * (p0.x * p1.y - p1.x * p0.y);
        if (p0.bulge != 0.0) {
            double c = hypot(p1.x - p0.x, p1.y - p0.y);
            double th = 4.0 * atan(p0.bulge);
            double sh = sin(th / 2);
            if (sh != 0.0) {
                double r = c / (2.0 * sh);
                A += 0.5 * r * r * (th - sin(th));
            }
        }
    }
    return A;
}

static mg_status do_points(mx_parser *p, mx_args *a, bool arcs, mx_value *out)
{
    static const char *const names[] = {"points"};
    mx_value *sl[1];
    mg_status s = mx_bind(p, a, names, 1, 1, sl);
    if (s != MG_OK)
        return s;
    if (!sl[0])
        return missing(p, a, "points");
    mx_value *L = sl[0];
    const char *want = arcs ? "a list of [x, y, bulge] points" : "a list of [x, y] points";
    if (L->k != MX_LIST) {
        char t[48];
        mx_value_type(L, t, sizeof t);
        return mx_fail(p, L->line, L->col, "%s() expects 'points' as %s, got %s", a->fname, want, t);
    }
    size_t n = L->nitems, minn = arcs ? 2 : 3;
    if (n < minn)
        return mx_fail(p, L->line, L->col, "%s() needs at least %zu points, got %zu", a->fname,
                       minn, n);
    mg_vertex *v = malloc(n * sizeof *v);
    if (!v)
        return oom(p, a);
    for (size_t i = 0; i < n && s == MG_OK; i++) {
        const mx_value *it = &L->items[i];
        if (it->n != 2 && !(arcs && it->n == 3))
            s = mx_fail(p, it->line, it->col, "%s() point %zu is a %d-vector; expected %s",
                        a->fname, i + 1, it->n, arcs ? "[x, y, bulge]" : "[x, y]");
        else {
            v[i].x = it->v[0];
            v[i].y = it->v[1];
            v[i].bulge = it->n == 3 ? it->v[2] : 0.0;
            if (fabs(v[i].bulge) > MX_MAX_BULGE)
                s = mx_fail(p, it->line, it->col, "|bulge| %g exceeds 1e6 (point %zu of %s)",
                            fabs(v[i].bulge), i + 1, a->fname);
        }
    }
    for (size_t i = 1; i < n && s == MG_OK; i++)
        if (v[i].x == v[i - 1].x && v[i].y == v[i - 1].y)
            s = mx_fail(p, L->items[i].line, L->items[i].col,
                        "zero-length segment between vertices %zu and %zu of %s", i, i + 1,
                        a->fname);
    if (s == MG_OK && v[n - 1].x == v[0].x && v[n - 1].y == v[0].y)
        s = mx_fail(p, L->items[n - 1].line, L->items[n - 1].col,
                    "zero-length segment between vertices %zu and 1 of %s: the last point "
                    "repeats the first (loops close by themselves; drop it)",
                    n, a->fname);
    if (s == MG_OK) {
        double ext = 0;
        for (size_t i = 0; i < n; i++)
            ext = fmax(ext, fmax(fabs(v[i].x / 2 - v[0].x / 2), fabs(v[i].y / 2 - v[0].y / 2)));
        double A = ext > 0 ? loop_area(v, n, (mg_vec2){v[0].x, v[0].y}, ext) : 0;
        if (!(fabs(A) > 1e-12))
            s = mx_fail(p, L->line, L->col, "%s() encloses no area%s", a->fname,
                        arcs ? "" : " (its points are collinear)");
    }
    if (s == MG_OK)
        s = leaf(p, a, v, n, out);
    free(v);
    return s;
}

/* Positional shapes for the booleans. */
static mg_status do_boolean(mx_parser *p, mx_args *a, shape_id id, mx_value *out)
{
    for (size_t i = 0; i < a->n; i++)
        if (a->a[i].name)
            return mx_fail(p, a->a[i].line, a->a[i].col, "%s() takes no named arguments",
                           a->fname);
    size_t mn = 1, mx = 0;
    mg_csg_kind kind = MG_CSG_UNION;
    switch (id) {
    case S_UNION: kind = MG_CSG_UNION; break;
    case S_INTERSECTION: kind = MG_CSG_INTERSECTION; break;
    case S_DIFFERENCE: kind = MG_CSG_DIFFERENCE; mn = 2; break;
    case S_XOR: kind = MG_CSG_XOR; mn = 2; mx = 2; break;
    default: kind = MG_CSG_COMPLEMENT; mn = 1; mx = 1; break;
    }
    if (a->n < mn || (mx && a->n > mx)) {
        if (mx == mn)
            return mx_fail(p, a->line, a->col, "%s() expects %zu shape%s, got %zu", a->fname, mn,
                           mn == 1 ? "" : "s", a->n);
        return mx_fail(p, a->line, a->col, "%s() expects at least %zu shape%s, got %zu", a->fname,
                       mn, mn == 1 ? "" : "s", a->n);
    }
    for (size_t i = 0; i < a->n; i++)
        if (a->a[i].v.k != MX_SHAPE) {
            char t[48];
            mx_value_type(&a->a[i].v, t, sizeof t);
            return mx_fail(p, a->a[i].v.line, a->a[i].v.col,
                           "%s() expects shapes, argument %zu is %s", a->fname, i + 1, t);
        }
    int kd = 0;
    for (size_t i = 0; i < a->n; i++)
        if (a->a[i].v.sdepth > kd)
            kd = a->a[i].v.sdepth;
    memset(out, 0, sizeof *out);
    out->k = MX_SHAPE;
    if (a->n == 1 && (id == S_UNION || id == S_INTERSECTION)) {
        out->sdepth = kd;
        out->shape = a->a[0].v.shape;
        a->a[0].v.shape = NULL;
        a->a[0].v.k = MX_NUM;
        return MG_OK;
    }
    int nd = 0;
    mg_status st = node_depth(p, a, kd, &nd);
    if (st != MG_OK)
        return st;
    mg_csg *c = mg_csg_new(kind);
    if (!c)
        return oom(p, a);
    c->line = a->line;
    c->col = a->col;
    out->sdepth = nd;
    for (size_t i = 0; i < a->n; i++) {
        mg_csg *k = a->a[i].v.shape;
        a->a[i].v.shape = NULL;
        a->a[i].v.k = MX_NUM;
        if (mg_csg_add_kid(c, k, NULL) != MG_OK) {
            mg_csg_free(c);
            return oom(p, a);
        }
    }
    out->shape = c;
    return MG_OK;
}

/* Leaf vertices of c once normalised: mg_csg_normalize writes xor(a, b) as
 * union(a - b, b - a), which doubles both operands, so a chain of xors grows as 2^depth. */
static double normalized_size(const mg_csg *c)
{
    double n = (double)c->loop.n;
    for (size_t i = 0; i < c->nkids; i++)
        n += normalized_size(c->kids[i]);
    return c->kind == MG_CSG_XOR && c->nkids == 2 ? 2 * n : n;
}

mg_status mx_normalize(mx_parser *p, mg_csg **c, int line, int col)
{
    double n = normalized_size(*c), now = (double)mg_csg_vertex_count(*c);
    mg_status st = MG_OK;
    if (n > MX_MAX_PROFILE)
        st = mx_fail(p, line, col,
                     "profile too complex: in canonical form (each xor(a, b) becomes "
                     "union(a - b, b - a)) it would have %.0f vertices, more than the limit of %u",
                     n, MX_MAX_PROFILE);
    else if (n > now)
        st = mx_charge(p, (size_t)(n - now), line, col);
    if (st != MG_OK) {
        mg_csg_free(*c);
        *c = NULL;
        return st;
    }
    *c = mg_csg_normalize(*c);
    if (!*c)
        return mg_fail(p->err, MG_ERR_NOMEM, p->file, line, col, "out of memory");
    return MG_OK;
}

bool mx_csg_finite(const mg_csg *c)
{
    if (!(fabs(c->amount) <= MG_MAX_LENGTH))
        return false;
    for (size_t i = 0; i < c->loop.n; i++)
        if (!(fabs(c->loop.v[i].x) <= MG_MAX_LENGTH) || !(fabs(c->loop.v[i].y) <= MG_MAX_LENGTH))
            return false;
    for (size_t i = 0; i < c->nkids; i++)
        if (!mx_csg_finite(c->kids[i]))
            return false;
    return true;
}

static mg_status apply(mx_parser *p, const mx_args *a, mg_csg *c, int sdepth,
                       const double A[2][2], mg_vec2 t, mx_value *out)
{
    mg_error e;
    mg_error_clear(&e);
    if (mg_csg_transform(c, A, t, &e) != MG_OK) {
        mg_csg_free(c);
        return mx_fail(p, a->line, a->col, "%s(): %s", a->fname, e.msg);
    }
    if (!mx_csg_finite(c)) {
        mg_csg_free(c);
        return mx_fail(p, a->line, a->col, "%s() coordinates exceed the limit of +-%.0f mm",
                       a->fname, MG_MAX_LENGTH);
    }
    clean_zeros(c);
    memset(out, 0, sizeof *out);
    out->k = MX_SHAPE;
    out->shape = c;
    out->sdepth = sdepth;
    return MG_OK;
}

static mg_status do_transform(mx_parser *p, mx_args *a, shape_id id, mx_value *out)
{
    static const char *const n_tr[] = {"shape", "offset"};
    static const char *const n_rot[] = {"shape", "angle", "about"};
    static const char *const n_mir[] = {"shape", "axis", "through"};
    static const char *const n_sc[] = {"shape", "factor"};
    const char *const *names = id == S_TRANSLATE ? n_tr : id == S_ROTATE ? n_rot
                               : id == S_MIRROR  ? n_mir : n_sc;
    size_t nn = (id == S_ROTATE || id == S_MIRROR) ? 3 : 2;
    mx_value *sl[3];
    mg_status s = mx_bind(p, a, names, nn, nn, sl);
    if (s != MG_OK)
        return s;
    for (size_t i = 0; i < 2; i++)
        if (!sl[i])
            return missing(p, a, names[i]);
    if (sl[0]->k != MX_SHAPE) {
        char t[48];
        mx_value_type(sl[0], t, sizeof t);
        return mx_fail(p, sl[0]->line, sl[0]->col, "%s() expects 'shape' as a shape, got %s",
                       a->fname, t);
    }
    double A[2][2] = {{1, 0}, {0, 1}};
    mg_vec2 t = {0, 0};
    double pt[2] = {0, 0};
    if (id == S_TRANSLATE) {
        double d[2];
        if ((s = mx_want_vec(p, a, "offset", sl[1], 2, d)) != MG_OK)
            return s;
        t.x = d[0];
        t.y = d[1];
    } else if (id == S_ROTATE) {
        double ang = 0;
        if ((s = mx_want_num(p, a, "angle", sl[1], &ang)) != MG_OK)
            return s;
        if (sl[2] && (s = mx_want_vec(p, a, "about", sl[2], 2, pt)) != MG_OK)
            return s;
        double cs = mx_cos_deg(ang), sn = mx_sin_deg(ang);
        A[0][0] = cs;
        A[0][1] = -sn;
        A[1][0] = sn;
        A[1][1] = cs;
        t.x = pt[0] - (A[0][0] * pt[0] + A[0][1] * pt[1]);
        t.y = pt[1] - (A[1][0] * pt[0] + A[1][1] * pt[1]);
    } else if (id == S_MIRROR) {
        double d[2];
        if ((s = mx_want_vec(p, a, "axis", sl[1], 2, d)) != MG_OK)
            return s;
        if (sl[2] && (s = mx_want_vec(p, a, "through", sl[2], 2, pt)) != MG_OK)
            return s;
        double m = fmax(fabs(d[0]), fabs(d[1]));
        if (m == 0.0)
            return mx_fail(p, sl[1]->line, sl[1]->col, "mirror() axis is zero");
        double dx = d[0] / m, dy = d[1] / m, l2 = dx * dx + dy * dy;
        A[0][0] = (2 * dx * dx - l2) / l2;
        A[0][1] = 2 * dx * dy / l2;
        A[1][0] = 2 * dx * dy / l2;
        A[1][1] = (2 * dy * dy - l2) / l2;
        t.x = pt[0] - (A[0][0] * pt[0] + A[0][1] * pt[1]);
        t.y = pt[1] - (A[1][0] * pt[0] + A[1][1] * pt[1]);
    } else {
        double k[2];
        if (sl[1]->k == MX_NUM) {
            k[0] = k[1] = sl[1]->v[0];
        } else if (sl[1]->k == MX_VEC && sl[1]->n == 2) {
            k[0] = sl[1]->v[0];
            k[1] = sl[1]->v[1];
        } else {
            char ty[48];
            mx_value_type(sl[1], ty, sizeof ty);
            return mx_fail(p, sl[1]->line, sl[1]->col,
                           "scale() expects 'factor' as a number or a 2-vector, got %s", ty);
        }
        if (k[0] == 0.0 || k[1] == 0.0)
            return mx_fail(p, sl[1]->line, sl[1]->col, "scale() factor is zero");
        A[0][0] = k[0];
        A[1][1] = k[1];
    }
    mg_csg *c = sl[0]->shape;
    int sd = sl[0]->sdepth;
    sl[0]->shape = NULL;
    sl[0]->k = MX_NUM;
    return apply(p, a, c, sd, A, t, out);
}

static mg_status do_morph(mx_parser *p, mx_args *a, shape_id id, mx_value *out)
{
    static const char *const n_off[] = {"shape", "distance"};
    static const char *const n_r[] = {"shape", "radius"};
    const char *const *names = id == S_OFFSET ? n_off : n_r;
    mx_value *sl[2];
    mg_status s = mx_bind(p, a, names, 2, 2, sl);
    if (s != MG_OK)
        return s;
    for (size_t i = 0; i < 2; i++)
        if (!sl[i])
            return missing(p, a, names[i]);
    double d = 0;
    if (sl[0]->k != MX_SHAPE) {
        char t[48];
        mx_value_type(sl[0], t, sizeof t);
        return mx_fail(p, sl[0]->line, sl[0]->col, "%s() expects 'shape' as a shape, got %s",
                       a->fname, t);
    }
    if ((s = mx_want_num(p, a, names[1], sl[1], &d)) != MG_OK)
        return s;
    if (id != S_OFFSET && d < 0)
        return mx_fail(p, sl[1]->line, sl[1]->col, "%s() radius must be >= 0, got %g", a->fname, d);
    mg_csg_kind kind = id == S_OFFSET ? MG_CSG_OFFSET : id == S_ERODE ? MG_CSG_ERODE
                       : id == S_DILATE ? MG_CSG_DILATE : id == S_OPEN ? MG_CSG_OPEN
                                                                       : MG_CSG_CLOSE;
    int nd = 0;
    if ((s = node_depth(p, a, sl[0]->sdepth, &nd)) != MG_OK)
        return s;
    mg_csg *c = mg_csg_new(kind);
    if (!c)
        return oom(p, a);
    c->amount = d;
    c->line = a->line;
    c->col = a->col;
    mg_csg *k = sl[0]->shape;
    sl[0]->shape = NULL;
    sl[0]->k = MX_NUM;
    if (mg_csg_add_kid(c, k, NULL) != MG_OK) {
        mg_csg_free(c);
        return oom(p, a);
    }
    memset(out, 0, sizeof *out);
    out->k = MX_SHAPE;
    out->shape = c;
    out->sdepth = nd;
    return MG_OK;
}

mg_status mx_call_shape(mx_parser *p, mx_args *args, mx_value *out)
{
    memset(out, 0, sizeof *out);
    int id = shape_index(args->fname, strlen(args->fname));
    switch ((shape_id)id) {
    case S_RECT: return do_rect(p, args, out);
    case S_CIRCLE: return do_circle(p, args, out);
    case S_POLYGON: return do_points(p, args, false, out);
    case S_POLYARC: return do_points(p, args, true, out);
    case S_TRAPEZOID: return do_trapezoid(p, args, out);
    case S_UNION:
    case S_INTERSECTION:
    case S_DIFFERENCE:
    case S_XOR:
    case S_COMPLEMENT: return do_boolean(p, args, (shape_id)id, out);
    case S_TRANSLATE:
    case S_ROTATE:
    case S_MIRROR:
    case S_SCALE: return do_transform(p, args, (shape_id)id, out);
    case S_OFFSET:
    case S_ERODE:
    case S_DILATE:
    case S_OPEN:
    case S_CLOSE: return do_morph(p, args, (shape_id)id, out);
    default: break;
    }
    return mg_fail(p->err, MG_ERR_INTERNAL, p->file, args->line, args->col, "unknown shape function");
}
