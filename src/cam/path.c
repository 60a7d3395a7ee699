/* cam toolpaths on 2D shapes: the bit centre's region of a cut, concentric-offset
 * clearing by step-down levels, ramp entries, the finish pass along the mill path.
 * See docs/cam.md, "Toolpath strategy". */
#include "migumi/cam.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define LINK_EPS 1e-7   /* mm: slack of the link-inside-K test */

void mg_cam_path_free(mg_cam_path *p)
{
    free(p->m);
    *p = (mg_cam_path){0};
}

static void push(mg_cam_path *p, mg_cam_move mv)
{
    if (p->n == p->cap) {
        size_t cap = p->cap ? 2 * p->cap : 256;
        mg_cam_move *m = realloc(p->m, cap * sizeof *m);
        if (!m) {
            p->failed = true;
            return;
        }
        p->m = m;
        p->cap = cap;
    }
    p->m[p->n++] = mv;
}

static mg_vec3 last_pos(const mg_cam_path *p) { return p->n ? p->m[p->n - 1].p : p->start; }

mg_status mg_cam_centre_region(const mg_shape *removed, const mg_shape *stock, double r, mg_shape *out,
                               mg_error *err)
{
    *out = (mg_shape){0};
    mg_shape mat = {0}, reach = {0}, box = {0}, air = {0}, free_ = {0}, cen = {0};
    mg_status st = mg_shape_boolean(removed, stock, MG_BOOL_INTERSECTION, &mat, err);
    if (st != MG_OK || mat.n == 0)
        goto done;
    /* Air: a frame 2r + 1 wider than the stock, minus the stock. */
    mg_bbox2 b = mg_shape_bbox(stock);
    double m = 2 * r + 1;
    if ((st = mg_shape_rect(b.minx - m, b.miny - m, b.maxx + m, b.maxy + m, &box, err)) != MG_OK)
        goto done;
    if ((st = mg_shape_boolean(&box, stock, MG_BOOL_DIFFERENCE, &air, err)) != MG_OK)
        goto done;
    if ((st = mg_shape_boolean(removed, &air, MG_BOOL_UNION, &free_, err)) != MG_OK)
        goto done;
    if ((st = mg_shape_erode(&free_, r, &cen, err)) != MG_OK)
        goto done;
    if ((st = mg_shape_dilate(&mat, r, &reach, err)) != MG_OK)
        goto done;
    st = mg_shape_boolean(&cen, &reach, MG_BOOL_INTERSECTION, out, err);
done:
    mg_shape_free(&mat);
    mg_shape_free(&reach);
    mg_shape_free(&box);
    mg_shape_free(&air);
    mg_shape_free(&free_);
    mg_shape_free(&cen);
    return st;
}

/* ---- moves ---- */

/* The loop l started at vertex s, reversed when rev (bulges negate). */
static mg_status oriented(const mg_loop *l, size_t s, bool rev, mg_loop *out, mg_error *err)
{
    mg_status st = mg_loop_init(out, l->n, err);
    if (st != MG_OK)
        return st;
    size_t n = l->n;
    for (size_t k = 0; k < n; k++) {
        if (!rev) {
            out->v[k] = l->v[(s + k) % n];
        } else {
            out->v[k] = l->v[(s + n - k) % n];
            out->v[k].bulge = -l->v[(s + 2 * n - k - 1) % n].bulge;
        }
    }
    return MG_OK;
}

static double seg_len(mg_vertex a, mg_vertex b)
{
    mg_arc arc;
    if (mg_seg_arc(a, b, &arc))
        return arc.r * fabs(arc.sweep);
    return hypot(b.x - a.x, b.y - a.y);
}

/* One segment a -> b ending at height z, feed f; very flat arcs as lines. */
static void seg_move(mg_cam_path *p, mg_vertex a, mg_vertex b, double z, double f)
{
    mg_cam_move mv = {.kind = MG_MOVE_LINE, .p = {b.x, b.y, z}, .feed = f};
    mg_arc arc;
    double chord = hypot(b.x - a.x, b.y - a.y);
    if (a.bulge != 0 && fabs(a.bulge) * chord / 2 >= MG_CAM_FLAT_ARC_SAGITTA && mg_seg_arc(a, b, &arc)) {
        mv.kind = MG_MOVE_ARC;
        mv.c = arc.c;
        mv.ccw = a.bulge > 0;
    }
    push(p, mv);
}

static double loop_len(const mg_loop *l)
{
    double s = 0;
    for (size_t i = 0; i < l->n; i++)
        s += seg_len(l->v[i], l->v[(i + 1) % l->n]);
    return s;
}

/* Ramp along the (oriented) loop from z0 down to z1 in whole laps. */
static void ramp(mg_cam_path *p, const mg_loop *l, double z0, double z1, const mg_cam_opts *o)
{
    double len = loop_len(l), dz = z0 - z1;
    if (dz <= 0 || len <= 0)
        return;
    double want = dz / tan(o->ramp_angle * MG_PI / 180);
    int laps = (int)ceil(want / len - 1e-9);
    if (laps < 1)
        laps = 1;
    if (laps > o->max_ramp_laps)
        laps = o->max_ramp_laps;
    double total = laps * len, done = 0;
    /* Vertical speed never above the plunge feed. */
    double f = fmin(o->tool.feed, o->tool.plunge_feed * total / dz);
    for (int k = 0; k < laps; k++)
        for (size_t i = 0; i < l->n; i++) {
            done += seg_len(l->v[i], l->v[(i + 1) % l->n]);
            double z = (k == laps - 1 && i == l->n - 1) ? z1 : z0 - dz * done / total;
            seg_move(p, l->v[i], l->v[(i + 1) % l->n], z, f);
        }
}

static void cut_loop(mg_cam_path *p, const mg_loop *l, double z, double f)
{
    for (size_t i = 0; i < l->n; i++)
        seg_move(p, l->v[i], l->v[(i + 1) % l->n], z, f);
}

/* Whether the straight centre move a -> b stays in K. */
static bool link_inside(const mg_shape *K, mg_vec2 a, mg_vec2 b, mg_ivals *iv)
{
    mg_vec2 d = mg_v2_sub(b, a);
    double len = mg_v2_len(d);
    if (len < LINK_EPS)
        return true;
    if (mg_shape_line(K, a, d, iv, NULL) != MG_OK)
        return false;
    double eps = LINK_EPS / len;
    for (size_t i = 0; i < iv->n; i++)
        if (iv->t[2 * i] <= eps && iv->t[2 * i + 1] >= 1 - eps)
            return true;
    return false;
}

typedef struct pocket_ctx {
    const mg_shape *K;
    const mg_cam_opts *o;
    mg_cam_path *p;
    mg_ivals iv;
} pocket_ctx;

static void retract(pocket_ctx *c)
{
    mg_vec3 q = last_pos(c->p);
    if (q.z < c->o->safe_height - 1e-12)
        push(c->p, (mg_cam_move){.kind = MG_MOVE_RAPID, .p = {q.x, q.y, c->o->safe_height}});
}

/* Go to the start of oriented loop l and bring the bit to level z (zprev: the level
 * above, cleared inside K): a link at z or zprev when it stays in K, else retract,
 * rapid over, rapid down into the cleared area and ramp. */
static void enter(pocket_ctx *c, const mg_loop *l, double zprev, double z)
{
    mg_vec3 q = last_pos(c->p);
    mg_vec2 a = {q.x, q.y}, b = {l->v[0].x, l->v[0].y};
    double f = c->o->tool.feed;
    if ((fabs(q.z - z) < 1e-12 || fabs(q.z - zprev) < 1e-12) && link_inside(c->K, a, b, &c->iv)) {
        if (mg_v2_len(mg_v2_sub(b, a)) > 0)
            push(c->p, (mg_cam_move){.kind = MG_MOVE_LINE, .p = {b.x, b.y, q.z}, .feed = f});
        ramp(c->p, l, q.z, z, c->o);
        return;
    }
    retract(c);
    push(c->p, (mg_cam_move){.kind = MG_MOVE_RAPID, .p = {b.x, b.y, c->o->safe_height}});
    double zc = zprev + c->o->clearance;
    if (zc < c->o->safe_height)
        push(c->p, (mg_cam_move){.kind = MG_MOVE_RAPID, .p = {b.x, b.y, zc}});
    push(c->p, (mg_cam_move){.kind = MG_MOVE_LINE, .p = {b.x, b.y, zprev}, .feed = c->o->tool.plunge_feed});
    ramp(c->p, l, zprev, z, c->o);
}

/* Cut every loop of ring shape R at level z, nearest start first. */
static mg_status cut_ring(pocket_ctx *c, const mg_shape *R, double zprev, double z, mg_error *err)
{
    bool *done = calloc(R->n ? R->n : 1, sizeof *done);
    if (!done)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_status st = MG_OK;
    for (size_t cnt = 0; cnt < R->n && st == MG_OK; cnt++) {
        mg_vec3 q = last_pos(c->p);
        size_t bl = 0, bv = 0;
        double best = INFINITY;
        for (size_t i = 0; i < R->n; i++)
            for (size_t k = 0; !done[i] && k < R->loops[i].n; k++) {
                double d = hypot(R->loops[i].v[k].x - q.x, R->loops[i].v[k].y - q.y);
                if (d < best) {
                    best = d;
                    bl = i;
                    bv = k;
                }
            }
        done[bl] = true;
        mg_loop l;
        st = oriented(&R->loops[bl], bv, c->o->conventional, &l, err);
        if (st != MG_OK)
            break;
        enter(c, &l, zprev, z);
        cut_loop(c->p, &l, z, c->o->tool.feed);
        mg_loop_free(&l);
    }
    free(done);
    return st;
}

/* The roughing rings offset(K, -a - j s), innermost last in the array. */
static mg_status make_rings(const mg_shape *K, double a, double s, double r, mg_shape **rings, size_t *n,
                            mg_error *err)
{
    *rings = NULL;
    *n = 0;
    size_t cap = 0;
    double d = a;
    mg_status st = MG_OK;
    for (int guard = 0; guard < 100000; guard++) {
        mg_shape R = {0};
        if ((st = mg_shape_offset(K, -d, &R, err)) != MG_OK)
            break;
        if (R.n == 0) {
            /* Past the last ring: when the step is wider than r, one ring r further in
             * may still be needed so that every centre lies within r of a ring. */
            if (s > r && *n > 0) {
                d = d - s + r;
                s = r;
                continue;
            }
            break;
        }
        if (*n == cap) {
            cap = cap ? 2 * cap : 8;
            mg_shape *nr = realloc(*rings, cap * sizeof *nr);
            if (!nr) {
                mg_shape_free(&R);
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                break;
            }
            *rings = nr;
        }
        (*rings)[(*n)++] = R;
        d += s;
    }
    return st;
}

static void free_rings(mg_shape *rings, size_t n)
{
    for (size_t i = 0; i < n; i++)
        mg_shape_free(&rings[i]);
    free(rings);
}

double mg_cam_path_time(const mg_cam_path *p, double rapid_rate, double *cut_len, double *rapid_len)
{
    double t = 0, cl = 0, rl = 0;
    mg_vec3 q = p->start;
    for (size_t i = 0; i < p->n; i++) {
        const mg_cam_move *m = &p->m[i];
        double len;
        if (m->kind == MG_MOVE_ARC) {
            double r = hypot(q.x - m->c.x, q.y - m->c.y);
            double a0 = atan2(q.y - m->c.y, q.x - m->c.x), a1 = atan2(m->p.y - m->c.y, m->p.x - m->c.x);
            double sw = m->ccw ? a1 - a0 : a0 - a1;
            while (sw <= 1e-12)
                sw += 2 * MG_PI;
            len = hypot(r * sw, m->p.z - q.z);
        } else {
            len = mg_v3_len(mg_v3_sub(m->p, q));
        }
        if (m->kind == MG_MOVE_RAPID) {
            rl += len;
            t += len / rapid_rate;
        } else {
            cl += len;
            t += len / m->feed;
        }
        q = m->p;
    }
    if (cut_len)
        *cut_len = cl;
    if (rapid_len)
        *rapid_len = rl;
    return t * 60.0;
}

mg_status mg_cam_pocket(const mg_shape *K, double ztop, double zfloor, const mg_cam_opts *o, mg_cam_path *path,
                        mg_cam_stats *stats, mg_error *err)
{
    mg_cam_stats s0 = {0};
    if (stats)
        *stats = s0;
    if (K->n == 0)
        return MG_OK;
    if (!(ztop > zfloor))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "pocket top %g is not above its floor %g", ztop, zfloor);
    const mg_cam_tool *t = &o->tool;
    double r = t->diameter / 2, step = t->stepover * t->diameter, a = t->finish_allowance;
    size_t first = path->n;
    if (path->n == 0)
        path->start = (mg_vec3){0, 0, o->safe_height};
    mg_shape *rings;
    size_t nr;
    mg_status st = make_rings(K, a, step, r, &rings, &nr, err);
    int nlev = (int)ceil((ztop - zfloor) / t->stepdown - 1e-9);
    if (nlev < 1)
        nlev = 1;
    pocket_ctx c = {.K = K, .o = o, .p = path};
    double dz = (ztop - zfloor) / nlev;
    for (int k = 1; k <= nlev && st == MG_OK; k++) {
        double zp = ztop - (k - 1) * dz, z = k == nlev ? zfloor : ztop - k * dz;
        /* Innermost ring first; ring 0 is ∂K itself (the finish) unless an allowance
         * keeps every ring back from it. */
        for (size_t j = nr; j-- > 0 && st == MG_OK;)
            st = cut_ring(&c, &rings[j], zp, z, err);
    }
    for (int k = 1; a > 0 && k <= nlev && st == MG_OK; k++) {
        double zp = ztop - (k - 1) * dz, z = k == nlev ? zfloor : ztop - k * dz;
        st = cut_ring(&c, K, zp, z, err);
    }
    retract(&c);
    mg_ivals_free(&c.iv);
    free_rings(rings, nr);
    if (st == MG_OK && path->failed)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    if (st == MG_OK && stats) {
        mg_cam_path sub = {.m = path->m + first, .n = path->n - first,
                           .start = first ? path->m[first - 1].p : path->start};
        stats->levels = nlev;
        stats->rings = (int)nr + (a > 0 ? 1 : 0);
        stats->time_s = mg_cam_path_time(&sub, o->rapid_rate, &stats->cut_length, &stats->rapid_length);
    }
    return st;
}
