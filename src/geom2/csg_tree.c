/* Memory, copying, comparison and transforms of loops, shapes and CSG trees. */
#include "migumi/geom2.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

mg_status mg_loop_init(mg_loop *l, size_t n, mg_error *err)
{
    l->n = 0;
    l->v = n ? calloc(n, sizeof *l->v) : NULL;
    if (n && !l->v)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    l->n = n;
    return MG_OK;
}

mg_status mg_loop_copy(mg_loop *dst, const mg_loop *src, mg_error *err)
{
    mg_status s = mg_loop_init(dst, src->n, err);
    if (s == MG_OK && src->n)
        memcpy(dst->v, src->v, src->n * sizeof *src->v);
    return s;
}

void mg_loop_free(mg_loop *l)
{
    if (!l)
        return;
    free(l->v);
    l->v = NULL;
    l->n = 0;
}

void mg_shape_free(mg_shape *s)
{
    if (!s)
        return;
    for (size_t i = 0; i < s->n; i++)
        mg_loop_free(&s->loops[i]);
    free(s->loops);
    s->loops = NULL;
    s->n = 0;
}

mg_status mg_shape_add_loop(mg_shape *s, const mg_loop *l, mg_error *err)
{
    mg_loop *n = realloc(s->loops, (s->n + 1) * sizeof *n);
    if (!n)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    s->loops = n;
    mg_status st = mg_loop_copy(&s->loops[s->n], l, err);
    if (st == MG_OK)
        s->n++;
    return st;
}

bool mg_shape_identical(const mg_shape *a, const mg_shape *b)
{
    if (a->n != b->n)
        return false;
    for (size_t l = 0; l < a->n; l++)
        if (a->loops[l].n != b->loops[l].n ||
            (a->loops[l].n && memcmp(a->loops[l].v, b->loops[l].v, a->loops[l].n * sizeof *a->loops[l].v) != 0))
            return false;
    return true;
}

mg_status mg_shape_copy(mg_shape *dst, const mg_shape *src, mg_error *err)
{
    dst->loops = NULL;
    dst->n = 0;
    for (size_t i = 0; i < src->n; i++) {
        mg_status st = mg_shape_add_loop(dst, &src->loops[i], err);
        if (st != MG_OK) {
            mg_shape_free(dst);
            return st;
        }
    }
    return MG_OK;
}

mg_csg *mg_csg_new(mg_csg_kind kind)
{
    mg_csg *c = calloc(1, sizeof *c);
    if (c)
        c->kind = kind;
    return c;
}

mg_csg *mg_csg_new_loop(const mg_vertex *v, size_t n)
{
    mg_csg *c = mg_csg_new(MG_CSG_LOOP);
    if (!c)
        return NULL;
    if (mg_loop_init(&c->loop, n, NULL) != MG_OK) {
        free(c);
        return NULL;
    }
    if (n)
        memcpy(c->loop.v, v, n * sizeof *v);
    return c;
}

mg_status mg_csg_add_kid(mg_csg *parent, mg_csg *kid, mg_error *err)
{
    mg_csg **k = realloc(parent->kids, (parent->nkids + 1) * sizeof *k);
    if (!k) {
        mg_csg_free(kid);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    parent->kids = k;
    parent->kids[parent->nkids++] = kid;
    return MG_OK;
}

mg_csg *mg_csg_clone(const mg_csg *c)
{
    if (!c)
        return NULL;
    mg_csg *d = c->kind == MG_CSG_LOOP ? mg_csg_new_loop(c->loop.v, c->loop.n) : mg_csg_new(c->kind);
    if (!d)
        return NULL;
    d->amount = c->amount;
    d->line = c->line;
    d->col = c->col;
    for (size_t i = 0; i < c->nkids; i++) {
        mg_csg *k = mg_csg_clone(c->kids[i]);
        if (!k || mg_csg_add_kid(d, k, NULL) != MG_OK) {
            mg_csg_free(d);
            return NULL;
        }
    }
    return d;
}

void mg_csg_free(mg_csg *c)
{
    if (!c)
        return;
    for (size_t i = 0; i < c->nkids; i++)
        mg_csg_free(c->kids[i]);
    free(c->kids);
    mg_loop_free(&c->loop);
    free(c);
}

const char *mg_csg_kind_name(mg_csg_kind k)
{
    static const char *names[] = {"loop", "union", "intersection", "difference", "xor",
                                  "complement", "offset", "erode", "dilate", "open", "close"};
    if ((unsigned)k < sizeof names / sizeof names[0])
        return names[k];
    return "?";
}

static bool near(double a, double b, double tol)
{
    return fabs(a - b) <= tol;
}

bool mg_csg_equal(const mg_csg *a, const mg_csg *b, double tol)
{
    if (!a || !b)
        return a == b;
    if (a->kind != b->kind || a->nkids != b->nkids || !near(a->amount, b->amount, tol))
        return false;
    if (a->kind == MG_CSG_LOOP) {
        if (a->loop.n != b->loop.n)
            return false;
        for (size_t i = 0; i < a->loop.n; i++) {
            const mg_vertex *p = &a->loop.v[i], *q = &b->loop.v[i];
            if (!near(p->x, q->x, tol) || !near(p->y, q->y, tol) || !near(p->bulge, q->bulge, tol))
                return false;
        }
    }
    for (size_t i = 0; i < a->nkids; i++)
        if (!mg_csg_equal(a->kids[i], b->kids[i], tol))
            return false;
    return true;
}

size_t mg_csg_vertex_count(const mg_csg *c)
{
    if (!c)
        return 0;
    size_t n = c->kind == MG_CSG_LOOP ? c->loop.n : 0;
    for (size_t i = 0; i < c->nkids; i++)
        n += mg_csg_vertex_count(c->kids[i]);
    return n;
}

bool mg_seg_arc(mg_vertex a, mg_vertex b, mg_arc *out)
{
    double b0 = a.bulge;
    double dx = b.x - a.x, dy = b.y - a.y;
    double L = sqrt(dx * dx + dy * dy);
    if (b0 == 0.0 || L == 0.0)
        return false;
    /* centre = midpoint + perp(chord) * (1 - b^2) / (4b); radius = L (1 + b^2) / (4|b|) */
    double k = (1.0 - b0 * b0) / (4.0 * b0);
    out->c.x = 0.5 * (a.x + b.x) - dy * k;
    out->c.y = 0.5 * (a.y + b.y) + dx * k;
    out->r = L * (1.0 + b0 * b0) / (4.0 * fabs(b0));
    out->a0 = atan2(a.y - out->c.y, a.x - out->c.x);
    out->sweep = 4.0 * atan(b0);
    return true;
}

static void bbox_add(mg_bbox2 *bb, double x, double y)
{
    if (x < bb->minx) bb->minx = x;
    if (y < bb->miny) bb->miny = y;
    if (x > bb->maxx) bb->maxx = x;
    if (y > bb->maxy) bb->maxy = y;
}

static mg_bbox2 bbox_empty(void)
{
    mg_bbox2 bb = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    return bb;
}

/* Does the angle `ang` lie on the arc starting at a0 sweeping `sweep` (signed)? */
static bool angle_on_arc(double ang, double a0, double sweep)
{
    double d = ang - a0;
    if (sweep < 0)
        d = -d;
    d = fmod(d, 2.0 * MG_PI);
    if (d < 0)
        d += 2.0 * MG_PI;
    return d <= fabs(sweep);
}

mg_bbox2 mg_loop_bbox(const mg_loop *l)
{
    mg_bbox2 bb = bbox_empty();
    for (size_t i = 0; i < l->n; i++) {
        mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
        bbox_add(&bb, a.x, a.y);
        mg_arc arc;
        if (!mg_seg_arc(a, b, &arc))
            continue;
        static const double dirs[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
        /* atan2 of dirs[q]: correctly rounded, so these exact doubles */
        static const double angs[4] = {0.0, 0.5 * MG_PI, MG_PI, -0.5 * MG_PI};
        for (int q = 0; q < 4; q++) {
            if (angle_on_arc(angs[q], arc.a0, arc.sweep))
                bbox_add(&bb, arc.c.x + arc.r * dirs[q][0], arc.c.y + arc.r * dirs[q][1]);
        }
    }
    return bb;
}

static mg_bbox2 bbox_union(mg_bbox2 a, mg_bbox2 b)
{
    mg_bbox2 r = {fmin(a.minx, b.minx), fmin(a.miny, b.miny), fmax(a.maxx, b.maxx), fmax(a.maxy, b.maxy)};
    return r;
}

mg_bbox2 mg_csg_bbox(const mg_csg *c)
{
    mg_bbox2 bb = bbox_empty();
    if (!c)
        return bb;
    switch (c->kind) {
    case MG_CSG_LOOP:
        return mg_loop_bbox(&c->loop);
    case MG_CSG_UNION:
    case MG_CSG_XOR:
        for (size_t i = 0; i < c->nkids; i++)
            bb = bbox_union(bb, mg_csg_bbox(c->kids[i]));
        return bb;
    case MG_CSG_INTERSECTION:
        if (c->nkids == 0)
            return bb;
        bb = mg_csg_bbox(c->kids[0]);
        for (size_t i = 1; i < c->nkids; i++) {
            mg_bbox2 k = mg_csg_bbox(c->kids[i]);
            bb.minx = fmax(bb.minx, k.minx);
            bb.miny = fmax(bb.miny, k.miny);
            bb.maxx = fmin(bb.maxx, k.maxx);
            bb.maxy = fmin(bb.maxy, k.maxy);
        }
        return bb;
    case MG_CSG_DIFFERENCE:
        return c->nkids ? mg_csg_bbox(c->kids[0]) : bb;
    case MG_CSG_COMPLEMENT: {
        mg_bbox2 inf = {-INFINITY, -INFINITY, INFINITY, INFINITY};
        return inf;
    }
    case MG_CSG_OFFSET:
    case MG_CSG_DILATE:
    case MG_CSG_CLOSE:
    case MG_CSG_ERODE:
    case MG_CSG_OPEN: {
        if (c->nkids == 0)
            return bb;
        bb = mg_csg_bbox(c->kids[0]);
        double grow = 0.0;
        if (c->kind == MG_CSG_OFFSET)
            grow = fmax(c->amount, 0.0);
        else if (c->kind == MG_CSG_DILATE || c->kind == MG_CSG_CLOSE)
            grow = fabs(c->amount);
        if (bb.minx <= bb.maxx) {
            bb.minx -= grow;
            bb.miny -= grow;
            bb.maxx += grow;
            bb.maxy += grow;
        }
        return bb;
    }
    }
    return bb;
}

mg_status mg_csg_transform(mg_csg *c, const double A[2][2], mg_vec2 t, mg_error *err)
{
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    /* A similarity has orthogonal columns of equal length. */
    double c0 = hypot(A[0][0], A[1][0]), c1 = hypot(A[0][1], A[1][1]);
    double dot = A[0][0] * A[0][1] + A[1][0] * A[1][1];
    double scale = sqrt(fabs(det));
    bool similar = fabs(c0 - c1) <= 1e-12 * fmax(c0, c1) && fabs(dot) <= 1e-12 * c0 * c1;
    if (det == 0.0 || !isfinite(det))
        return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col, "transform is singular");
    if (c->kind == MG_CSG_LOOP) {
        bool has_arc = false;
        for (size_t i = 0; i < c->loop.n; i++)
            has_arc |= c->loop.v[i].bulge != 0.0;
        if (has_arc && !similar)
            return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col,
                           "non-uniform scale of a shape with arcs (arcs would become ellipses)");
        for (size_t i = 0; i < c->loop.n; i++) {
            mg_vertex *v = &c->loop.v[i];
            double x = A[0][0] * v->x + A[0][1] * v->y + t.x;
            double y = A[1][0] * v->x + A[1][1] * v->y + t.y;
            v->x = x;
            v->y = y;
            if (det < 0)
                v->bulge = -v->bulge;
        }
        return MG_OK;
    }
    if (c->kind >= MG_CSG_OFFSET) {
        if (!similar)
            return mg_fail(err, MG_ERR_INPUT, NULL, c->line, c->col,
                           "non-uniform scale of %s() is not defined", mg_csg_kind_name(c->kind));
        c->amount *= scale;
    }
    for (size_t i = 0; i < c->nkids; i++) {
        mg_status s = mg_csg_transform(c->kids[i], A, t, err);
        if (s != MG_OK)
            return s;
    }
    return MG_OK;
}

static mg_csg *binary(mg_csg_kind kind, mg_csg *a, mg_csg *b)
{
    mg_csg *c = mg_csg_new(kind);
    if (!c || !a || !b || mg_csg_add_kid(c, a, NULL) != MG_OK) {
        mg_csg_free(c);
        mg_csg_free(a);
        mg_csg_free(b);
        return NULL;
    }
    if (mg_csg_add_kid(c, b, NULL) != MG_OK) {
        mg_csg_free(c);
        return NULL;
    }
    return c;
}

/* a - b1 - ... with every union among the b's spliced into the list. */
static mg_csg *splice_difference(mg_csg *c)
{
    size_t n = 1;
    for (size_t i = 1; i < c->nkids; i++)
        n += c->kids[i]->kind == MG_CSG_UNION ? c->kids[i]->nkids : 1;
    if (n == c->nkids)
        return c;
    mg_csg **k = malloc(n * sizeof *k);
    if (!k) {
        mg_csg_free(c);
        return NULL;
    }
    size_t w = 0;
    k[w++] = c->kids[0];
    for (size_t i = 1; i < c->nkids; i++) {
        mg_csg *b = c->kids[i];
        if (b->kind != MG_CSG_UNION) {
            k[w++] = b;
            continue;
        }
        for (size_t m = 0; m < b->nkids; m++)
            k[w++] = b->kids[m];
        b->nkids = 0;
        mg_csg_free(b);
    }
    free(c->kids);
    c->kids = k;
    c->nkids = w;
    return c;
}

mg_csg *mg_csg_normalize(mg_csg *c)
{
    if (!c)
        return NULL;
    for (size_t i = 0; i < c->nkids; i++) {
        c->kids[i] = mg_csg_normalize(c->kids[i]);
        if (!c->kids[i]) {
            for (size_t m = i + 1; m < c->nkids; m++)
                mg_csg_free(c->kids[m]);
            c->nkids = i;
            mg_csg_free(c);
            return NULL;
        }
    }
    if (c->kind == MG_CSG_DIFFERENCE)
        return splice_difference(c);
    if (c->kind == MG_CSG_XOR && c->nkids == 2) {
        mg_csg *a = c->kids[0], *b = c->kids[1];
        int line = c->line, col = c->col;
        c->nkids = 0;
        mg_csg_free(c);
        mg_csg *ab = binary(MG_CSG_DIFFERENCE, mg_csg_clone(a), mg_csg_clone(b));
        mg_csg *ba = binary(MG_CSG_DIFFERENCE, b, a);
        mg_csg *u = binary(MG_CSG_UNION, ab ? splice_difference(ab) : NULL, ba ? splice_difference(ba) : NULL);
        if (u) {
            u->line = line;
            u->col = col;
        }
        return u;
    }
    return c;
}
