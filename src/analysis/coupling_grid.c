/* Coupling metrics, voxel pass: the line intervals of every prism tabulated on the grid.
 *
 * Every grid line runs along the world axis L at fixed world coordinates (cI, cJ) taken
 * from a fixed set of values per axis (the sub-line offsets of every cell). When a
 * prism's frame and its part's placement map the world axes onto the prism's axes by a
 * signed permutation whose entries are exactly 0 and +-1, every local coordinate of a
 * line is computed by the same floating-point operations from one world coordinate:
 * then for a "side" prism (its normal across the lines) the line's 2D line in the profile
 * depends only on the world coordinate along the profile (w), and whether the line lies
 * in the prism's depth range only on the other one. The 2D intervals are computed once
 * per value of w, by the same call (mg_prism_line) the per-line path makes, so every line
 * gets bit for bit the intervals it would get from a query of its own. Other prisms
 * (along the lines, oblique, placed by a general rotation) are asked per line as before.
 * See coupling.h. */
#include "coupling.h"

#include <stdlib.h>
#include <string.h>

enum { GP_SIDE, GP_QUERY, GP_PLANAR };

typedef struct gprism {
    const mg_eval_part *pt;
    const mg_prism *pr;
    int kind;
    int w;              /* side: 0 = the lists follow the I coordinate, 1 = J */
    uint32_t *id;       /* side: list (in the pool) per value along w; 0 = empty */
    unsigned char *in;  /* side: the line lies in the depth range, per value along the other axis */
    bool axial;         /* query: along the lines with an exact map (one constant interval or none) */
    unsigned char *rowin; /* axial: the row's coordinate lies in the profile's box, per value along I */
    mg_vec3 dl;         /* the line direction in the part frame (the same for every line) */
    double lc[3][3];    /* not side: the line's origin in the prism's frame, lc[0] cI + lc[1] cJ + lc[2] */
    double dd[3];       /* not side: the line's direction in the prism's frame */
    mg_bbox2 *lbox;     /* query (not axial), two loops or more: the loops' boxes, widened */
    size_t nlbox;
} gprism;

struct an_grid {
    size_t np, nprism;
    size_t *first;      /* np + 1 */
    gprism *p;
    mg_ivals *pool;     /* pool[0]: empty */
    size_t npool, cappool;
    long n[2];
    double *c[2];       /* world coordinates of the line values along I and J */
    int ax[2];          /* the world axes I and J */
    int L;
    double tmin, tmax;
};

static bool unit_entry(double x) { return x == 0.0 || x == 1.0 || x == -1.0; }

/* Is the map world -> prism local of part pt an exact signed permutation? */
static bool exact_map(const mg_eval_part *pt, const mg_prism *pr)
{
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            if (!unit_entry(pt->inv.rot[i][k]))
                return false;
    const mg_vec3 *ax[3] = {&pr->frame.u, &pr->frame.v, &pr->frame.n};
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            if (!unit_entry(mg_v3_get(*ax[i], k)))
                return false;
    return true;
}

/* The local coordinate (0 = x, 1 = y, 2 = z) world axis a maps to. */
static int local_of(const mg_eval_part *pt, const mg_prism *pr, int a)
{
    mg_vec3 r = mg_xform_rotate(&pt->inv, axis_vec(a));
    if (mg_v3_dot(r, pr->frame.u) != 0)
        return 0;
    if (mg_v3_dot(r, pr->frame.v) != 0)
        return 1;
    return 2;
}

static mg_vec3 world_point(const an_grid *g, double cI, double cJ)
{
    mg_vec3 p = {0, 0, 0};
    mg_v3_set(&p, g->ax[0], cI);
    mg_v3_set(&p, g->ax[1], cJ);
    return p;
}

static mg_status pool_add(an_grid *g, const mg_ivals *s, uint32_t *id, mg_error *err)
{
    if (s->n == 0) {
        *id = 0;
        return MG_OK;
    }
    if (g->npool == g->cappool) {
        size_t nc = g->cappool ? 2 * g->cappool : 64;
        mg_ivals *np = realloc(g->pool, nc * sizeof *np);
        if (!np || nc > UINT32_MAX)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
        memset(np + g->cappool, 0, (nc - g->cappool) * sizeof *np);
        g->pool = np;
        g->cappool = nc;
    }
    mg_status st = mg_ivals_copy(s, &g->pool[g->npool], err);
    if (st)
        return st;
    *id = (uint32_t)g->npool++;
    return MG_OK;
}

static bool ivals_equal(const mg_ivals *a, const mg_ivals *b)
{
    return a->n == b->n && (a->n == 0 || memcmp(a->t, b->t, 2 * a->n * sizeof *a->t) == 0);
}

/* Lists of a side prism for every value along w; equal lists of neighbouring values
 * (the same cell offset one cell back, or the value before) share an id. */
static mg_status side_tables(an_grid *g, gprism *gp, long stride, mg_ivals *tmp, mg_error *err)
{
    int w = gp->w, o = 1 - w;
    mg_prism open = *gp->pr; /* the 2D intervals without the depth range */
    open.zlo = -INFINITY;
    open.zhi = INFINITY;
    mg_vec3 dl = mg_xform_rotate(&gp->pt->inv, axis_vec(g->L));
    gp->id = calloc((size_t)g->n[w], sizeof *gp->id);
    gp->in = calloc((size_t)g->n[o], sizeof *gp->in);
    if (!gp->id || !gp->in)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
    for (long f = 0; f < g->n[w]; f++) {
        double cw = g->c[w][f], co = g->c[o][0];
        mg_vec3 p = w == 0 ? world_point(g, cw, co) : world_point(g, co, cw);
        mg_vec3 q = mg_xform_apply(&gp->pt->inv, p);
        mg_status st = mg_prism_line(&open, q, dl, tmp, err);
        if (st)
            return st;
        long back[2] = {f - 1, f - stride};
        bool found = false;
        for (int b = 0; b < 2 && !found; b++)
            if (back[b] >= 0 && ivals_equal(&g->pool[gp->id[back[b]]], tmp)) {
                gp->id[f] = gp->id[back[b]];
                found = true;
            }
        if (!found && (st = pool_add(g, tmp, &gp->id[f], err)))
            return st;
    }
    for (long f = 0; f < g->n[o]; f++) {
        double co = g->c[o][f], cw = g->c[w][0];
        mg_vec3 p = w == 0 ? world_point(g, cw, co) : world_point(g, co, cw);
        mg_vec3 q = mg_xform_apply(&gp->pt->inv, p);
        /* as the per-line query decides it (eval.c, prism_geo: a line across the normal) */
        double Z0 = mg_v3_dot(mg_v3_sub(q, gp->pr->frame.origin), gp->pr->frame.n);
        gp->in[f] = gp->pr->index && !(Z0 < gp->pr->zlo || Z0 > gp->pr->zhi);
    }
    return MG_OK;
}

/* A prism whose profile plane holds the lines' direction exactly (no rounding in dZ) and
 * that is not along them: planar (see an_line_memo). */
static bool planar(const gprism *gp)
{
    const mg_frame *f = &gp->pr->frame;
    double len = mg_v3_len(gp->dl);
    mg_vec2 d2 = {mg_v3_dot(gp->dl, f->u), mg_v3_dot(gp->dl, f->v)};
    return mg_v3_dot(gp->dl, f->n) == 0.0 && len > 0 && mg_v2_len(d2) > 1e-6 * len;
}

/* The map from a line's coordinates (cI, cJ) to its origin and direction in the prism's
 * frame, for the culling of cuts (prism_range). */
static void line_map(const an_grid *g, gprism *gp)
{
    const mg_frame *f = &gp->pr->frame;
    const mg_vec3 ax[3] = {f->u, f->v, f->n};
    mg_vec3 o = mg_v3_sub(mg_xform_apply(&gp->pt->inv, (mg_vec3){0, 0, 0}), f->origin);
    mg_vec3 eI = mg_xform_rotate(&gp->pt->inv, axis_vec(g->ax[0]));
    mg_vec3 eJ = mg_xform_rotate(&gp->pt->inv, axis_vec(g->ax[1]));
    mg_vec3 dl = gp->dl = mg_xform_rotate(&gp->pt->inv, axis_vec(g->L));
    for (int k = 0; k < 3; k++) {
        gp->lc[0][k] = mg_v3_dot(eI, ax[k]);
        gp->lc[1][k] = mg_v3_dot(eJ, ax[k]);
        gp->lc[2][k] = mg_v3_dot(o, ax[k]);
        gp->dd[k] = mg_v3_dot(dl, ax[k]);
    }
}

/* An axial prism's 2D point has one coordinate (lI: 0 = x, 1 = y) from the line's I
 * value alone (an exact map: the same operations give the same bits whatever J is); a
 * row whose value lies outside the profile's box has no interval on any of its lines, as
 * mg_prism_line decides it (prism_line_trivial: the box test first). */
static mg_status axial_rows(const an_grid *g, gprism *gp, int lI, mg_error *err)
{
    if (lI == 2)
        return MG_OK; /* cannot be: I lies across the axis */
    gp->rowin = calloc((size_t)g->n[0], sizeof *gp->rowin);
    if (!gp->rowin)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
    const mg_prism *pr = gp->pr;
    for (long f = 0; f < g->n[0]; f++) {
        mg_vec3 q = mg_v3_sub(mg_xform_apply(&gp->pt->inv, world_point(g, g->c[0][f], g->c[1][0])), pr->frame.origin);
        double x = mg_v3_dot(q, lI == 0 ? pr->frame.u : pr->frame.v);
        gp->rowin[f] = lI == 0 ? x >= pr->bbox.minx && x <= pr->bbox.maxx : x >= pr->bbox.miny && x <= pr->bbox.maxy;
    }
    return MG_OK;
}

/* A queried prism whose profile has several loops: their boxes, widened by 1e-6 (1 + S)
 * (S: the largest coordinate; the queries' own tolerance is 2e-9 times a scale of at most
 * 2 S). A 2D line that misses every one has no interval (no segment near it, and its one
 * piece is outside), so the query can be left out there (the tenon band between the two
 * bands of an oblique groove). */
static mg_status loop_boxes(gprism *gp, mg_error *err)
{
    const mg_shape *sh = &gp->pr->shape;
    if (sh->n < 2)
        return MG_OK;
    const mg_bbox2 *b = &gp->pr->bbox;
    double S = fmax(fmax(fabs(b->minx), fabs(b->maxx)), fmax(fabs(b->miny), fabs(b->maxy)));
    double m = 1e-6 * (1 + S);
    if (!(gp->lbox = malloc(sh->n * sizeof *gp->lbox)))
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
    for (size_t i = 0; i < sh->n; i++) {
        mg_bbox2 l = mg_loop_bbox(&sh->loops[i]);
        if (l.minx > l.maxx)
            continue;
        gp->lbox[gp->nlbox++] = (mg_bbox2){l.minx - m, l.miny - m, l.maxx + m, l.maxy + m};
    }
    return MG_OK;
}

/* Does line (cI, cJ) miss every widened loop box (all four corners strictly on one side)? */
static bool misses_loops(const gprism *gp, double cI, double cJ)
{
    if (!gp->lbox)
        return false;
    double ox = gp->lc[0][0] * cI + gp->lc[1][0] * cJ + gp->lc[2][0];
    double oy = gp->lc[0][1] * cI + gp->lc[1][1] * cJ + gp->lc[2][1];
    double dx = gp->dd[0], dy = gp->dd[1];
    for (size_t i = 0; i < gp->nlbox; i++) {
        const mg_bbox2 *b = &gp->lbox[i];
        double cx[4] = {b->minx, b->maxx, b->maxx, b->minx}, cy[4] = {b->miny, b->miny, b->maxy, b->maxy};
        int pos = 0, neg = 0;
        for (int k = 0; k < 4; k++) {
            double sg = (cx[k] - ox) * dy - (cy[k] - oy) * dx;
            pos += sg > 0;
            neg += sg < 0;
        }
        if (pos != 4 && neg != 4)
            return false;
    }
    return true;
}

static mg_status classify(an_grid *g, gprism *gp, long stride, mg_ivals *tmp, mg_error *err)
{
    line_map(g, gp);
    gp->kind = GP_QUERY;
    if (!gp->pr->index)
        return MG_OK;
    if (!exact_map(gp->pt, gp->pr)) {
        if (planar(gp))
            gp->kind = GP_PLANAR;
        return gp->kind == GP_QUERY ? loop_boxes(gp, err) : MG_OK;
    }
    int lL = local_of(gp->pt, gp->pr, g->L), lI = local_of(gp->pt, gp->pr, g->ax[0]);
    if (lL == 2) {
        gp->axial = true;
        return axial_rows(g, gp, lI, err);
    }
    gp->kind = GP_SIDE;
    gp->w = lI == 2 ? 1 : 0; /* the transverse axis that stays in the profile plane */
    return side_tables(g, gp, stride, tmp, err);
}

void an_grid_free(an_grid *g)
{
    if (!g)
        return;
    for (size_t i = 0; i < g->nprism; i++) {
        free(g->p[i].id);
        free(g->p[i].in);
        free(g->p[i].rowin);
        free(g->p[i].lbox);
    }
    for (size_t i = 0; i < g->npool; i++)
        mg_ivals_free(&g->pool[i]);
    free(g->pool);
    free(g->p);
    free(g->first);
    free(g->c[0]);
    free(g->c[1]);
    free(g);
}

/* Line values along I and J: cell i, offset o of k^2 (the sub-line offsets of
 * coupling_voxel.c, computed by the same expression). */
static double *axis_values(const vox_ctx *v, int axis, int k, long *n)
{
    int nsub = k * k;
    *n = v->n[axis] * nsub;
    double *c = malloc((size_t)*n * sizeof *c);
    if (!c)
        return NULL;
    for (long f = 0; f < *n; f++) {
        long i = f / nsub;
        int o = (int)(f % nsub);
        double oi = ((double)o + 0.5) / nsub;
        c[f] = mg_v3_get(v->lo, axis) + ((double)i + oi) * v->h;
    }
    return c;
}

mg_status an_grid_build(const vox_ctx *v, const mg_eval *e, int k, an_grid **out, mg_error *err)
{
    *out = NULL;
    an_grid *g = calloc(1, sizeof *g);
    if (!g)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
    g->np = e->nparts;
    g->L = v->L;
    g->ax[0] = v->I;
    g->ax[1] = v->J;
    g->tmin = mg_v3_get(v->lo, v->L) - v->h;
    g->tmax = g->tmin + v->h * (double)(v->n[v->L] + 2);
    g->c[0] = axis_values(v, v->I, k, &g->n[0]);
    g->c[1] = axis_values(v, v->J, k, &g->n[1]);
    g->first = calloc(g->np + 1, sizeof *g->first);
    size_t np = 0;
    for (size_t x = 0; x < e->nparts; x++)
        np += 1 + e->parts[x].ncuts;
    g->p = calloc(np ? np : 1, sizeof *g->p);
    mg_ivals tmp = {0};
    mg_status st = MG_OK;
    if (!g->c[0] || !g->c[1] || !g->first || !g->p)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
    if (!st && !(g->pool = calloc(64, sizeof *g->pool)))
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
    g->cappool = g->pool ? 64 : 0;
    g->npool = 1; /* pool[0]: the empty list */
    for (size_t x = 0; x < e->nparts && !st; x++) {
        const mg_eval_part *pt = &e->parts[x];
        g->first[x] = g->nprism;
        for (size_t c = 0; c <= pt->ncuts && !st; c++) {
            gprism *gp = &g->p[g->nprism++];
            gp->pt = pt;
            gp->pr = c == 0 ? &pt->stock : &pt->cuts[c - 1];
            st = classify(g, gp, (long)k * k, &tmp, err);
        }
    }
    g->first[e->nparts] = g->nprism;
    mg_ivals_free(&tmp);
    if (st) {
        an_grid_free(g);
        return st;
    }
    *out = g;
    return MG_OK;
}

size_t an_grid_nprism(const an_grid *g) { return g->nprism; }

static bool row_kind(const gprism *gp) { return gp->kind == GP_SIDE || gp->rowin; }

bool an_grid_rows(const an_grid *g)
{
    for (size_t i = 0; i < g->nprism; i++)
        if (!row_kind(&g->p[i]))
            return false;
    return true;
}

bool an_grid_row_sig(const an_grid *g, long fI, uint32_t *sig)
{
    for (size_t i = 0; i < g->nprism; i++) {
        const gprism *gp = &g->p[i];
        if (!row_kind(gp) || (gp->kind != GP_SIDE && gp->rowin[fI]))
            return false; /* an axial prism that may be met on this row */
        sig[i] = gp->kind != GP_SIDE ? 0 : gp->w == 0 ? gp->id[fI] : gp->in[fI];
    }
    return true;
}

/* ---- planar prisms: lists by the exact 2D line
 *
 * For a line whose direction lies in a prism's profile plane with dZ exactly 0,
 * mg_prism_line (src/eval/eval.c, prism_geo) decides the depth range for the whole line
 * from Z0, and the intervals are otherwise a function of the 2D line (p2, d2) alone (the
 * slab is [-inf, inf]). d2 is the same on every line of the grid, so lines whose p2 has
 * the same bits get the same list: each thread keeps the lists it computed, keyed by the
 * prism and p2's bits, and the per-line work is Z0, p2 and a lookup. Oblique cuts (the
 * 45 degree joints) with lines along the stock's long axis are of this kind: many lines
 * share p2 (the lattice steps along the diagonal), and a full memo only costs queries. */
#define LM_ENTRIES ((size_t)1 << 17)  /* lists per thread */
#define LM_CHUNK ((size_t)1 << 16)    /* doubles per data chunk */
#define LM_CHUNKS 64                  /* data chunks per thread, at most (32 MiB) */

typedef struct lm_slot {
    uint64_t x, y;
    uint32_t prism, entry; /* entry + 1; 0: free */
} lm_slot;

struct an_line_memo {
    lm_slot *slot;         /* nslot (a power of 2, at least twice n), at most 2 LM_ENTRIES */
    size_t nslot;
    mg_ivals *ent;         /* LM_ENTRIES views into the chunks (never moved) */
    size_t n;
    double *chunk[LM_CHUNKS];
    size_t nchunk, used;   /* doubles used in the last chunk */
};

static void line_memo_free(an_line_memo *m)
{
    if (!m)
        return;
    for (size_t c = 0; c < m->nchunk; c++)
        free(m->chunk[c]);
    free(m->slot);
    free(m->ent);
    free(m);
}

static an_line_memo *line_memo_new(void)
{
    an_line_memo *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->nslot = 1024;
    m->slot = calloc(m->nslot, sizeof *m->slot);
    m->ent = calloc(LM_ENTRIES, sizeof *m->ent);
    if (!m->slot || !m->ent) {
        line_memo_free(m);
        return NULL;
    }
    return m;
}

static uint64_t bits_of(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

/* The slot of (prism, x, y): its entry's or the free one where it goes. */
static lm_slot *line_memo_slot(an_line_memo *m, uint32_t prism, uint64_t x, uint64_t y)
{
    uint64_t h = (x ^ ((uint64_t)prism << 40)) * 0x9e3779b97f4a7c15ULL;
    h = (h ^ (h >> 29) ^ y) * 0xff51afd7ed558ccdULL;
    h ^= h >> 32;
    size_t mask = m->nslot - 1;
    for (size_t s = (size_t)h & mask;; s = (s + 1) & mask) {
        lm_slot *e = &m->slot[s];
        if (e->entry == 0 || (e->x == x && e->y == y && e->prism == prism))
            return e;
    }
}

/* Twice the slots (false when there is no memory: the memo stays as it is). */
static bool line_memo_grow(an_line_memo *m)
{
    lm_slot *old = m->slot;
    size_t n = m->nslot;
    if (!(m->slot = calloc(2 * n, sizeof *m->slot))) {
        m->slot = old;
        return false;
    }
    m->nslot = 2 * n;
    for (size_t i = 0; i < n; i++)
        if (old[i].entry)
            *line_memo_slot(m, old[i].prism, old[i].x, old[i].y) = old[i];
    free(old);
    return true;
}

/* Keep a copy of iv under slot e (of prism, x, y); its entry + 1, 0 when the memo is
 * full (e is not used after a return). */
static uint32_t line_memo_put(an_line_memo *m, lm_slot *e, uint32_t prism, uint64_t x, uint64_t y,
                              const mg_ivals *iv)
{
    size_t need = 2 * iv->n;
    if (m->n == LM_ENTRIES || need > LM_CHUNK)
        return 0;
    if (2 * (m->n + 1) > m->nslot) {
        if (!line_memo_grow(m))
            return 0;
        e = line_memo_slot(m, prism, x, y);
    }
    if (need > 0 && (m->nchunk == 0 || m->used + need > LM_CHUNK)) {
        if (m->nchunk == LM_CHUNKS || !(m->chunk[m->nchunk] = malloc(LM_CHUNK * sizeof(double))))
            return 0;
        m->nchunk++;
        m->used = 0;
    }
    double *t = need ? m->chunk[m->nchunk - 1] + m->used : NULL;
    if (need)
        memcpy(t, iv->t, need * sizeof *t);
    m->used += need;
    m->ent[m->n] = (mg_ivals){t, iv->n, iv->n};
    *e = (lm_slot){x, y, prism, (uint32_t)++m->n};
    return e->entry;
}

mg_status an_grid_scratch_init(const an_grid *g, an_grid_scratch *s, mg_error *err)
{
    memset(s, 0, sizeof *s);
    s->q = calloc(g->nprism ? g->nprism : 1, sizeof *s->q);
    s->list = calloc(g->nprism ? g->nprism : 1, sizeof *s->list);
    bool planars = false;
    for (size_t i = 0; i < g->nprism; i++)
        planars = planars || g->p[i].kind == GP_PLANAR;
    if (!s->q || !s->list || (planars && !(s->lm = line_memo_new()))) {
        an_grid_scratch_free(s);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel tables)");
    }
    return MG_OK;
}

void an_grid_scratch_free(an_grid_scratch *s)
{
    if (s->q)
        for (size_t i = 0; i < s->nq; i++)
            mg_ivals_free(&s->q[i]);
    free(s->q);
    free(s->list);
    mg_ivals_free(&s->c);
    line_memo_free(s->lm);
    memset(s, 0, sizeof *s);
}

static double dmax(double a, double b) { return a > b ? a : b; }
static double dmin(double a, double b) { return a < b ? a : b; }

/* A range of t that holds every interval of line (cI, cJ) in the prism: its depth range
 * and its profile's box. The queries' own clipping uses the box widened by 2e-9 times
 * the shape's scale; the margin here, 1e-6 (1 + scale) mm, holds that and the round-off
 * of this computation many times over (slabs the line crosses at less than 1e-3 are not
 * used: no bound from them). Only a cull: a cut whose range misses the stock's span
 * changes no interval of its part. */
static void prism_range(const gprism *gp, double cI, double cJ, double *lo, double *hi)
{
    const mg_prism *pr = gp->pr;
    double o[3];
    for (int k = 0; k < 3; k++)
        o[k] = gp->lc[0][k] * cI + gp->lc[1][k] * cJ + gp->lc[2][k];
    double S = dmax(dmax(fabs(pr->bbox.minx), fabs(pr->bbox.maxx)), dmax(fabs(pr->bbox.miny), fabs(pr->bbox.maxy)));
    S = dmax(S, dmax(dmax(fabs(o[0]), fabs(o[1])), fabs(o[2])));
    if (isfinite(pr->zlo))
        S = dmax(S, fabs(pr->zlo));
    const double m = 1e-6 * (1 + S);
    double c0[3] = {pr->bbox.minx - m, pr->bbox.miny - m, pr->zlo - m};
    double c1[3] = {pr->bbox.maxx + m, pr->bbox.maxy + m, pr->zhi + m};
    double a = -INFINITY, b = INFINITY;
    for (int k = 0; k < 3; k++) {
        if (fabs(gp->dd[k]) < 1e-3)
            continue;
        double u = (c0[k] - o[k]) / gp->dd[k], w = (c1[k] - o[k]) / gp->dd[k];
        a = dmax(a, dmin(u, w));
        b = dmin(b, dmax(u, w));
    }
    *lo = a - m;
    *hi = b + m;
}

/* A planar prism's list on the line: Z0 and p2 as prism_geo computes them (the same
 * operations on the same point), then the memo; a list not in it is queried (and kept
 * when there is room). Ids: the memo entry + 1 (equal ids, equal lists). */
static mg_status planar_list(const an_grid *g, size_t i, mg_vec3 p, an_grid_scratch *s, uint32_t *key,
                             bool *keyed, mg_error *err)
{
    const gprism *gp = &g->p[i];
    const mg_prism *pr = gp->pr;
    mg_vec3 q = mg_xform_apply(&gp->pt->inv, p), r = mg_v3_sub(q, pr->frame.origin);
    double Z0 = mg_v3_dot(r, pr->frame.n);
    key[i] = 0;
    s->list[i] = &g->pool[0];
    if (Z0 < pr->zlo || Z0 > pr->zhi)
        return MG_OK;
    uint64_t x = bits_of(mg_v3_dot(r, pr->frame.u)), y = bits_of(mg_v3_dot(r, pr->frame.v));
    lm_slot *e = line_memo_slot(s->lm, (uint32_t)i, x, y);
    uint32_t id = e->entry;
    if (id == 0) {
        mg_status st = mg_prism_line(pr, q, gp->dl, &s->q[i], err);
        if (st)
            return st;
        if (!(id = line_memo_put(s->lm, e, (uint32_t)i, x, y, &s->q[i]))) {
            s->list[i] = &s->q[i];
            key[i] = s->q[i].n > 0;
            if (s->q[i].n > 0)
                *keyed = false;
            return MG_OK;
        }
    }
    s->list[i] = &s->lm->ent[id - 1];
    key[i] = s->list[i]->n > 0 ? id : 0;
    return MG_OK;
}

/* One prism's list on the line into s->list[i] and its id into key[i]. */
static mg_status prism_list(const an_grid *g, size_t i, mg_vec3 p, const long f[2], an_grid_scratch *s,
                            uint32_t *key, bool *keyed, mg_error *err)
{
    const gprism *gp = &g->p[i];
    if (gp->kind == GP_SIDE) {
        uint32_t id = gp->in[f[1 - gp->w]] ? gp->id[f[gp->w]] : 0;
        key[i] = id;
        s->list[i] = &g->pool[id];
        return MG_OK;
    }
    if (gp->kind == GP_PLANAR)
        return planar_list(g, i, p, s, key, keyed, err);
    if (misses_loops(gp, g->c[0][f[0]], g->c[1][f[1]])) {
        key[i] = 0;
        s->list[i] = &g->pool[0];
        return MG_OK;
    }
    mg_status st = mg_prism_line(gp->pr, mg_xform_apply(&gp->pt->inv, p), gp->dl, &s->q[i], err);
    if (st)
        return st;
    s->list[i] = &s->q[i];
    key[i] = s->q[i].n > 0;
    if (s->q[i].n > 0 && !gp->axial)
        *keyed = false;
    return MG_OK;
}

mg_status an_grid_line(const an_grid *g, long fI, long fJ, an_grid_scratch *s, uint32_t *key, bool *keyed,
                       mg_error *err)
{
    mg_vec3 p = world_point(g, g->c[0][fI], g->c[1][fJ]);
    long f[2] = {fI, fJ};
    *keyed = true;
    s->nq = g->nprism;
    for (size_t x = 0; x < g->np; x++) {
        size_t a = g->first[x], b = g->first[x + 1];
        mg_status st = prism_list(g, a, p, f, s, key, keyed, err);
        if (st)
            return st;
        /* the span of the stock's clipped intervals: a cut outside it changes nothing
         * (a difference with intervals that at most touch leaves the part as it is),
         * so it counts as empty, and so do all cuts of a part with no stock here */
        const mg_ivals *sl = s->list[a];
        double s0 = INFINITY, s1 = -INFINITY;
        for (size_t k = 0; k < sl->n; k++) {
            double lo = fmax(sl->t[2 * k], g->tmin), hi = fmin(sl->t[2 * k + 1], g->tmax);
            if (hi > lo) {
                s0 = fmin(s0, lo);
                s1 = fmax(s1, hi);
            }
        }
        for (size_t c = a + 1; c < b; c++) {
            const gprism *gp = &g->p[c];
            bool skip = !(s1 > s0);
            if (!skip && gp->kind != GP_SIDE) {
                double lo, hi;
                prism_range(gp, g->c[0][fI], g->c[1][fJ], &lo, &hi);
                skip = !(hi > s0 && lo < s1);
            }
            if (skip) {
                key[c] = 0;
                s->list[c] = &g->pool[0];
                continue;
            }
            if ((st = prism_list(g, c, p, f, s, key, keyed, err)))
                return st;
        }
    }
    return MG_OK;
}

/* The part's intervals from its prisms' lists, as mg_eval_part_line_local makes them. */
mg_status an_grid_part(const an_grid *g, size_t x, an_grid_scratch *s, mg_ivals *out, mg_error *err)
{
    mg_ivals_clear(out);
    size_t a = g->first[x], b = g->first[x + 1];
    const mg_ivals *st0 = s->list[a];
    mg_status st;
    for (size_t i = 0; i < st0->n; i++) {
        double lo = fmax(st0->t[2 * i], g->tmin), hi = fmin(st0->t[2 * i + 1], g->tmax);
        if (hi > lo && (st = mg_ivals_push(out, lo, hi, err)))
            return st;
    }
    for (size_t c = a + 1; c < b && out->n > 0; c++) {
        if (s->list[c]->n == 0)
            continue;
        st = mg_ivals_combine(out, s->list[c], MG_IV_DIFF, &s->c, err);
        if (st)
            return st;
        mg_ivals t = *out;
        *out = s->c;
        s->c = t;
    }
    return MG_OK;
}

/* ---- events for the one-sweep counts */

static mg_status events_reserve(an_events *ev, size_t n, mg_error *err)
{
    if (n <= ev->cap)
        return MG_OK;
    size_t nc = ev->cap ? ev->cap : 64;
    while (nc < n)
        nc *= 2;
    an_event *e = realloc(ev->e, nc * sizeof *e);
    if (e)
        ev->e = e;
    an_event *t = e ? realloc(ev->tmp, nc * sizeof *t) : NULL;
    if (!e || !t)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel events)");
    ev->tmp = t;
    ev->cap = nc;
    return MG_OK;
}

/* One run: iv's intervals clipped to [lo, hi] (kept when longer than zero, as
 * an_grid_part keeps the stock's; lo = -inf, hi = inf: as they are). */
mg_status an_events_add(an_events *ev, const mg_ivals *iv, uint32_t part, int stock, double lo, double hi,
                        mg_error *err)
{
    if (iv->n == 0)
        return MG_OK;
    mg_status st = events_reserve(ev, ev->n + 2 * iv->n, err);
    if (st)
        return st;
    if (ev->nrun == ev->caprun) {
        size_t nc = ev->caprun ? 2 * ev->caprun : 32;
        size_t *r = realloc(ev->run, nc * sizeof *r);
        if (!r)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory (voxel events)");
        ev->run = r;
        ev->caprun = nc;
    }
    size_t n0 = ev->n;
    for (size_t i = 0; i < iv->n; i++) {
        double a = iv->t[2 * i], b = iv->t[2 * i + 1];
        if (stock) {
            a = fmax(a, lo);
            b = fmin(b, hi);
            if (!(b > a))
                continue;
        }
        ev->e[ev->n++] = (an_event){a, part, 1, (int16_t)stock};
        ev->e[ev->n++] = (an_event){b, part, -1, (int16_t)stock};
    }
    if (ev->n > n0)
        ev->run[ev->nrun++] = n0;
    return MG_OK;
}

mg_status an_grid_events(const an_grid *g, const an_grid_scratch *s, uint32_t base, an_events *ev, mg_error *err)
{
    for (size_t x = 0; x < g->np; x++) {
        size_t a = g->first[x], b = g->first[x + 1], n0 = ev->n;
        mg_status st = an_events_add(ev, s->list[a], base + (uint32_t)x, 1, g->tmin, g->tmax, err);
        if (st)
            return st;
        if (ev->n == n0)
            continue; /* no stock on the line: the cuts do not matter */
        for (size_t c = a + 1; c < b; c++)
            if ((st = an_events_add(ev, s->list[c], base + (uint32_t)x, 0, 0, 0, err)))
                return st;
    }
    return MG_OK;
}

/* Bottom-up merge of the sorted runs (stable; equal t may come in any order, the sweep
 * takes all events at one t together). */
mg_status an_events_sort(an_events *ev, mg_error *err)
{
    (void)err;
    while (ev->nrun > 1) {
        size_t w = 0, nr = 0;
        for (size_t r = 0; r < ev->nrun; r += 2) {
            size_t a = ev->run[r], am = r + 1 < ev->nrun ? ev->run[r + 1] : ev->n;
            size_t bm = r + 2 < ev->nrun ? ev->run[r + 2] : ev->n, b = am;
            ev->run[nr++] = w;
            while (a < am && b < bm)
                ev->tmp[w++] = ev->e[b].t < ev->e[a].t ? ev->e[b++] : ev->e[a++];
            while (a < am)
                ev->tmp[w++] = ev->e[a++];
            while (b < bm)
                ev->tmp[w++] = ev->e[b++];
        }
        an_event *t = ev->e;
        ev->e = ev->tmp;
        ev->tmp = t;
        ev->nrun = nr;
    }
    return MG_OK;
}

void an_events_free(an_events *ev)
{
    free(ev->e);
    free(ev->tmp);
    free(ev->run);
    memset(ev, 0, sizeof *ev);
}
