/* Layer 2: optimise a whole joint (supplement Algorithm 1, §2.1-2.2).
 *
 * For every tool direction n (cuts grouped by |n_i . n| ~ 1):
 *  1. slicing planes orthogonal to n every `slice_step` mm over the stocks' extent;
 *  2. signature of a plane = the set of extrusions it meets (aligned cuts: the plane is
 *     above the cut's floor; other cuts: the plane crosses the cut prism's extent along
 *     n, clipped to its part's stock); planes with equal signatures form one equivalence
 *     set, represented by the middle plane of its longest run, with weight = number of
 *     planes x slice_step (the extrusion length it stands for);
 *  3. per set (heaviest first) a slice problem: F_k = section of part k with the cuts of
 *     this direction removed (other directions frozen at their current, millable state),
 *     the aligned cuts' design profiles in the plane, paths initialised from MO at
 *     r_start * r; a cut already optimised in a heavier set is frozen there (a cut is one
 *     extrusion, so it has one mill path);
 *  4. the optimised cuts get the profile dilate(polyarc(g), r) in their own frame.
 * A cut thinner than the bit (empty erosion) is frozen at its "air path", the millable
 * part of its design when the bit also moves in the air around the stock (air_path);
 * a cut in no slice is written as its air opening or open(profile, r) (air_open), so
 * every output cut is millable as written (MG_CUTS_AS_WRITTEN).
 * Directions are processed in order of first appearance; each sees the previous ones'
 * results as fixed. */
#include "migumi/analysis.h"
#include "optimize/flip.h"
#include "optimize/joint_guard.h"
#include "optimize/lock.h"
#include "optimize/slice_ctx.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SLICE_STEP 0.5 /* mm between slicing planes (paper-notes §13 #9) */

static double dot3(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static mg_vec3 sub3(mg_vec3 a, mg_vec3 b) { return (mg_vec3){a.x - b.x, a.y - b.y, a.z - b.z}; }
static mg_vec3 axpy3(mg_vec3 a, double s, mg_vec3 b) { return (mg_vec3){a.x + s * b.x, a.y + s * b.y, a.z + s * b.z}; }

static mg_vec3 unit3(mg_vec3 a)
{
    double l = sqrt(dot3(a, a));
    return l > 0.0 ? (mg_vec3){a.x / l, a.y / l, a.z / l} : a;
}

/* out = A p + t on every vertex (A orthogonal; bulges negate when det A < 0). */
mg_status opt_shape_xform(const mg_shape *in, const double A[2][2], mg_vec2 t, mg_shape *out, mg_error *err)
{
    mg_status st = mg_shape_copy(out, in, err);
    if (st != MG_OK)
        return st;
    bool flip = A[0][0] * A[1][1] - A[0][1] * A[1][0] < 0.0;
    for (size_t l = 0; l < out->n; l++)
        for (size_t i = 0; i < out->loops[l].n; i++) {
            mg_vertex *v = &out->loops[l].v[i];
            double x = A[0][0] * v->x + A[0][1] * v->y + t.x, y = A[1][0] * v->x + A[1][1] * v->y + t.y;
            v->x = x;
            v->y = y;
            if (flip)
                v->bulge = -v->bulge;
        }
    if (flip) {
        /* a reflection reverses the orientation: reverse the loops (bulge of segment i
         * moves to the reversed segment and changes sign once more) */
        for (size_t l = 0; l < out->n; l++) {
            mg_loop *lp = &out->loops[l];
            size_t n = lp->n;
            mg_vertex *w = malloc(n * sizeof *w);
            if (!w)
                return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            for (size_t i = 0; i < n; i++) {
                size_t src = n - 1 - i;              /* vertex order reversed */
                size_t seg = (src + n - 1) % n;      /* segment that ended at src */
                w[i].x = lp->v[src].x;
                w[i].y = lp->v[src].y;
                w[i].bulge = -lp->v[seg].bulge;
            }
            memcpy(lp->v, w, n * sizeof *w);
            free(w);
        }
    }
    return MG_OK;
}

/* p_cut = A p_slice + t for a slice frame S and a cut frame C with parallel normals. */
void opt_frame_map(const mg_frame *S, const mg_frame *C, double A[2][2], mg_vec2 *t)
{
    A[0][0] = dot3(S->u, C->u);
    A[0][1] = dot3(S->v, C->u);
    A[1][0] = dot3(S->u, C->v);
    A[1][1] = dot3(S->v, C->v);
    mg_vec3 d = sub3(S->origin, C->origin);
    t->x = dot3(d, C->u);
    t->y = dot3(d, C->v);
}

static void cut_to_slice(const mg_frame *S, const mg_frame *C, double B[2][2], mg_vec2 *tb)
{
    double A[2][2];
    mg_vec2 t;
    opt_frame_map(S, C, A, &t);
    B[0][0] = A[0][0];
    B[0][1] = A[1][0];
    B[1][0] = A[0][1];
    B[1][1] = A[1][1];
    tb->x = -(B[0][0] * t.x + B[0][1] * t.y);
    tb->y = -(B[1][0] * t.x + B[1][1] * t.y);
}

/* dilate(polyarc(g), r) as a CSG tree (XOR of the loops = the even-odd region). */
mg_csg *opt_dilated_profile(const mg_shape *g, double r)
{
    mg_csg *d = mg_csg_new(MG_CSG_DILATE);
    if (!d)
        return NULL;
    d->amount = r;
    mg_csg *body = g->n == 1 ? NULL : mg_csg_new(MG_CSG_XOR);
    if (g->n != 1 && !body) {
        mg_csg_free(d);
        return NULL;
    }
    for (size_t l = 0; l < g->n; l++) {
        mg_csg *leaf = mg_csg_new_loop(g->loops[l].v, g->loops[l].n);
        if (!leaf || mg_csg_add_kid(body ? body : d, leaf, NULL) != MG_OK) {
            mg_csg_free(leaf);
            mg_csg_free(body);
            mg_csg_free(d);
            return NULL;
        }
    }
    if (body && mg_csg_add_kid(d, body, NULL) != MG_OK) {
        mg_csg_free(body);
        mg_csg_free(d);
        return NULL;
    }
    return d;
}

typedef struct gcut {
    size_t part, cut;
    mg_vec3 n;
    mg_frame frame;
    double depth, radius;
    long group;
    mg_shape design; /* eval(profile), cut frame */
    mg_shape opt;    /* optimised mill path, cut frame */
    mg_shape seed;   /* a cut added on a mating part (seeded): its region as the flip stage
                      * wrote it, cut frame; its design is empty (it removes nothing by design) */
    bool seeded;
    bool has_seed;   /* the path starts from `seed` (seeded cuts; every cut with --refine) */
    bool done;
    /* the slice stage's other candidates for the joint guard (joint_guard.h), cut frame,
     * n == 0: none; `mo` MO's path there (erode(f, r)), to leave out a candidate equal to
     * it; `slice` the slice set that gave `opt` (-1: none) */
    mg_shape alt[OPT_ALT_N], mo;
    long slice;
} gcut;

static mg_status rect_shape(mg_bbox2 b, mg_shape *out, mg_error *err)
{
    mg_loop l;
    mg_status st = mg_loop_init(&l, 4, err);
    if (st != MG_OK)
        return st;
    l.v[0] = (mg_vertex){b.minx, b.miny, 0.0};
    l.v[1] = (mg_vertex){b.maxx, b.miny, 0.0};
    l.v[2] = (mg_vertex){b.maxx, b.maxy, 0.0};
    l.v[3] = (mg_vertex){b.minx, b.maxy, 0.0};
    st = mg_shape_from_loops(&l, 1, out, err);
    mg_loop_free(&l);
    return st;
}

static mg_bbox2 grow_box(mg_bbox2 b, double m) { return (mg_bbox2){b.minx - m, b.miny - m, b.maxx + m, b.maxy + m}; }

/* The millable part of a frozen cut's design f when the bit may also move in the air
 * around the stock: P = open((R - S) ∪ f, r) ∩ R0, with S the union of the stock's
 * sections across the cut's depth (cut frame), R a box well around both and R0 the box
 * of f grown by 2r + 0.5 (every disk of the opening that meets f lies in R0, so P is
 * open wherever it meets the stock). P ∩ S ⊆ f: it never removes material the design
 * keeps. `bare` is the joint with no cuts. out->n == 0: no usable result. */
static mg_status air_open(const mg_eval *bare, const gcut *G, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    double r = G->radius;
    if (!(G->depth > 0.01) || G->design.n == 0)
        return MG_OK;
    mg_shape S = {0}, R = {0}, fr = {0}, O = {0}, R0 = {0};
    mg_status st = MG_OK;
    for (int k = 0; k < 5 && st == MG_OK; k++) {
        mg_frame pl = G->frame;
        double z = -G->depth * (1.0 - ((double)k + 0.5) / 5.0);
        pl.origin = axpy3(G->frame.origin, z, G->n);
        mg_shape sec = {0};
        st = mg_eval_part_section(&bare->parts[G->part], &pl, 1e-3, &sec, err);
        if (st == MG_OK && sec.n) {
            if (S.n == 0) {
                S = sec;
                sec = (mg_shape){0};
            } else {
                mg_shape u = {0};
                st = mg_shape_boolean(&S, &sec, MG_BOOL_UNION, &u, err);
                mg_shape_free(&S);
                S = u;
            }
        }
        mg_shape_free(&sec);
    }
    if (st != MG_OK || S.n == 0)
        goto done;
    mg_bbox2 bs = mg_shape_bbox(&S), bf = mg_shape_bbox(&G->design);
    mg_bbox2 big = {fmin(bs.minx, bf.minx), fmin(bs.miny, bf.miny), fmax(bs.maxx, bf.maxx), fmax(bs.maxy, bf.maxy)};
    st = rect_shape(grow_box(big, 4.0 * r + 1.0), &R, err);
    if (st == MG_OK)
        st = mg_shape_boolean(&R, &S, MG_BOOL_DIFFERENCE, &fr, err);
    if (st == MG_OK) {
        mg_shape u = {0};
        st = mg_shape_boolean(&fr, &G->design, MG_BOOL_UNION, &u, err);
        mg_shape_free(&fr);
        fr = u;
    }
    if (st == MG_OK)
        st = mg_shape_open(&fr, r, &O, err);
    if (st == MG_OK)
        st = rect_shape(grow_box(bf, 2.0 * r + 0.5), &R0, err);
    if (st == MG_OK && O.n)
        st = mg_shape_boolean(&O, &R0, MG_BOOL_INTERSECTION, out, err);
done:
    mg_shape_free(&S);
    mg_shape_free(&R);
    mg_shape_free(&fr);
    mg_shape_free(&O);
    mg_shape_free(&R0);
    if (st != MG_OK)
        mg_shape_free(out);
    return st;
}

/* A shape as a CSG tree: one loop leaf, or the XOR (even-odd region) of its loops. */
static mg_csg *shape_csg(const mg_shape *g)
{
    if (g->n == 1)
        return mg_csg_new_loop(g->loops[0].v, g->loops[0].n);
    mg_csg *body = mg_csg_new(MG_CSG_XOR);
    if (!body)
        return NULL;
    for (size_t l = 0; l < g->n; l++) {
        mg_csg *leaf = mg_csg_new_loop(g->loops[l].v, g->loops[l].n);
        if (!leaf || mg_csg_add_kid(body, leaf, NULL) != MG_OK) {
            mg_csg_free(leaf);
            mg_csg_free(body);
            return NULL;
        }
    }
    return body;
}

typedef struct prog_wrap {
    mg_opt_progress_fn fn;
    void *user;
    char label[128];
} prog_wrap;

static void prog_cb(void *user, const char *stage, int iter, int total, double loss)
{
    (void)stage;
    prog_wrap *w = user;
    w->fn(w->user, w->label, iter, total, loss);
}

typedef struct sigset {
    unsigned char *bits; /* nplanes x ncuts */
    size_t ncut;
} sigset;

/* Remove the cuts of group gi from a joint (in place). */
static void drop_group_cuts(mg_joint *w, const gcut *gc, size_t ng, long gi)
{
    for (size_t k = 0; k < w->nparts; k++) {
        mg_part *p = &w->parts[k];
        size_t o = 0;
        for (size_t c = 0; c < p->ncuts; c++) {
            bool drop = false;
            for (size_t g = 0; g < ng; g++)
                if (gc[g].group == gi && gc[g].part == k && gc[g].cut == c)
                    drop = true;
            if (drop) {
                free(p->cuts[c].name);
                mg_csg_free(p->cuts[c].profile);
            } else {
                p->cuts[o++] = p->cuts[c];
            }
        }
        p->ncuts = o;
    }
}

/* In a slice plane: the mill path of the millable part of a cut f thinner than the bit
 * when the bit may also move in the air around the stock: g = erode((R - S) ∪ f, r) ∩ R0,
 * with S the part's stock section, R a box well around both, R0 the box of f grown by
 * 2r + 0.5. dilate(g, r) ∩ S ⊆ f (it never removes material the design keeps) and
 * dilate(g, r) ⊇ open((R - S) ∪ f, r) ∩ f. out->n == 0: none. */
static mg_status air_path(const mg_eval *abare, size_t part, const mg_frame *plane, const mg_shape *f, double r,
                          mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (!abare || f->n == 0 || !(r > 0.0))
        return MG_OK;
    mg_shape S = {0}, R = {0}, fr = {0}, E = {0}, R0 = {0};
    mg_status st = mg_eval_part_section(&abare->parts[part], plane, 1e-3, &S, err);
    if (st != MG_OK || S.n == 0)
        goto done;
    mg_bbox2 bs = mg_shape_bbox(&S), bf = mg_shape_bbox(f);
    mg_bbox2 big = {fmin(bs.minx, bf.minx), fmin(bs.miny, bf.miny), fmax(bs.maxx, bf.maxx), fmax(bs.maxy, bf.maxy)};
    st = rect_shape(grow_box(big, 4.0 * r + 1.0), &R, err);
    if (st == MG_OK)
        st = mg_shape_boolean(&R, &S, MG_BOOL_DIFFERENCE, &fr, err);
    if (st == MG_OK) {
        mg_shape u = {0};
        st = mg_shape_boolean(&fr, f, MG_BOOL_UNION, &u, err);
        mg_shape_free(&fr);
        fr = u;
    }
    if (st == MG_OK)
        st = mg_shape_erode(&fr, r, &E, err);
    if (st == MG_OK)
        st = rect_shape(grow_box(bf, 2.0 * r + 0.5), &R0, err);
    if (st == MG_OK && E.n)
        st = mg_shape_boolean(&E, &R0, MG_BOOL_INTERSECTION, out, err);
done:
    mg_shape_free(&S);
    mg_shape_free(&R);
    mg_shape_free(&fr);
    mg_shape_free(&E);
    mg_shape_free(&R0);
    if (st != MG_OK)
        mg_shape_free(out);
    return st;
}

/* A seeded cut's path in the slice: erode(seed, r0) at the schedule's start radius, whose
 * dilation by r0 is the seed region (the flip stage writes r-open regions). */
static mg_status seed_path(const gcut *G, const mg_frame *plane, mg_slice_cut *c, mg_error *err)
{
    double B[2][2];
    mg_vec2 tb;
    cut_to_slice(plane, &G->frame, B, &tb);
    mg_shape sd = {0}, g = {0};
    mg_status st = opt_shape_xform(&G->seed, B, tb, &sd, err);
    double r0 = c->start_radius > 0.0 && c->start_radius < c->radius ? c->start_radius : c->radius;
    c->start_radius = r0;
    if (st == MG_OK)
        st = mg_shape_erode(&sd, r0, &g, err);
    mg_shape_free(&sd);
    if (st != MG_OK)
        return st;
    mg_shape_free(&c->path);
    c->path = g;
    return MG_OK;
}

/* A baseline of slice P, paths at the full radius: MO (g = erode(f, r)) or, with odf,
 * the ODF initialisation; a cut with a seed starts from its seed either way. Its slice V
 * (0.1 mm grid) and total loss. */
static mg_status slice_baseline(const mg_slice_problem *P, const gcut *gc, const size_t *gid, const mg_frame *plane,
                                const mg_opt_options *o, bool odf, mg_slice_problem *M, double *ov, double *gp,
                                double *loss, mg_error *err)
{
    memset(M, 0, sizeof *M);
    M->nparts = P->nparts;
    M->ncuts = P->ncuts;
    M->weight = P->weight;
    M->parts = calloc(P->nparts + 1, sizeof *M->parts);
    M->cuts = calloc(P->ncuts + 1, sizeof *M->cuts);
    mg_status st = MG_OK;
    if (!M->parts || !M->cuts)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t p = 0; p < P->nparts && st == MG_OK; p++)
        st = mg_shape_copy(&M->parts[p].fixed, &P->parts[p].fixed, err);
    for (size_t i = 0; i < P->ncuts && st == MG_OK; i++) {
        M->cuts[i].part = P->cuts[i].part;
        M->cuts[i].radius = P->cuts[i].radius;
        M->cuts[i].frozen = P->cuts[i].frozen;
        st = mg_shape_copy(&M->cuts[i].design, &P->cuts[i].design, err);
        if (st == MG_OK)
            st = mg_shape_copy(&M->cuts[i].path, &P->cuts[i].path, err);
    }
    mg_opt_options full = *o;
    full.r_start = 1.0;
    if (st == MG_OK)
        st = odf ? mg_slice_init_odf(M, &full, err) : mg_slice_init_mo(M, &full, err);
    /* the baseline of a cut with a seed is its seed (the flip stage's region) */
    for (size_t i = 0; i < M->ncuts && st == MG_OK; i++)
        if (!M->cuts[i].frozen && gc[gid[i]].has_seed)
            st = seed_path(&gc[gid[i]], plane, &M->cuts[i], err);
    if (st == MG_OK)
        st = mg_slice_violation(M, 0.1, ov, gp, err);
    mg_slice_terms t0;
    if (st == MG_OK)
        st = mg_slice_loss(M, o, NULL, MG_TERM_ALL, &t0, NULL, err);
    if (st == MG_OK)
        *loss = t0.total;
    return st;
}

/* The descent once more on slice P, from the paths of its baseline M at the target
 * radius (no ramp); with adopt, P keeps the new result when its slice V (0.1 mm grid) is
 * lower than *ov + *gp, else its old paths. rpaths (P->ncuts, may be NULL) get the
 * restart's own paths either way. */
static mg_status restart_at_baseline(mg_slice_problem *P, const mg_slice_problem *M, const mg_opt_options *o,
                                     bool adopt, mg_opt_report *rep, double *ov, double *gp, mg_shape *rpaths,
                                     mg_error *err)
{
    mg_slice_problem Q;
    memset(&Q, 0, sizeof Q);
    Q.nparts = P->nparts;
    Q.ncuts = P->ncuts;
    Q.weight = P->weight;
    Q.parts = P->parts; /* shared, read only */
    Q.cuts = calloc(P->ncuts + 1, sizeof *Q.cuts);
    if (!Q.cuts)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_status st = MG_OK;
    for (size_t i = 0; i < P->ncuts && st == MG_OK; i++) {
        Q.cuts[i] = P->cuts[i];
        Q.cuts[i].design = (mg_shape){0};
        Q.cuts[i].path = (mg_shape){0};
        Q.cuts[i].start_radius = P->cuts[i].radius;
        st = mg_shape_copy(&Q.cuts[i].design, &P->cuts[i].design, err);
        if (st == MG_OK)
            st = mg_shape_copy(&Q.cuts[i].path, &M->cuts[i].path, err);
    }
    mg_opt_options full = *o;
    full.r_start = 1.0;
    mg_opt_report qrep;
    double qov = 0, qgp = 0;
    if (st == MG_OK)
        st = mg_slice_optimize(&Q, &full, &qrep, err);
    if (st == MG_OK)
        st = mg_slice_violation(&Q, 0.1, &qov, &qgp, err);
    for (size_t i = 0; i < P->ncuts && st == MG_OK && rpaths; i++)
        st = mg_shape_copy(&rpaths[i], &Q.cuts[i].path, err); /* the restart's own result */
    if (st == MG_OK && adopt && qov + qgp < *ov + *gp) {
        for (size_t i = 0; i < P->ncuts; i++) {
            mg_shape t = P->cuts[i].path;
            P->cuts[i].path = Q.cuts[i].path;
            Q.cuts[i].path = t;
        }
        *ov = qov;
        *gp = qgp;
        *rep = qrep;
    }
    Q.parts = NULL;
    Q.nparts = 0;
    mg_slice_problem_free(&Q);
    return st;
}

#define CAND_MO OPT_ALT_N     /* cand[]: MO's path after the OPT_ALT_N candidates */
#define CAND_N (OPT_ALT_N + 1)

/* cand[i * CAND_N + t] = a copy of cut i's path in P (frozen cuts: none). */
static mg_status copy_paths(const mg_slice_problem *P, mg_shape *cand, int t, mg_error *err)
{
    mg_status st = MG_OK;
    for (size_t i = 0; i < P->ncuts && st == MG_OK; i++) {
        mg_shape *d = &cand[i * CAND_N + (size_t)t];
        mg_shape_free(d);
        if (!P->cuts[i].frozen)
            st = mg_shape_copy(d, &P->cuts[i].path, err);
    }
    return st;
}

/* G's candidates for the joint guard from the slice frame (cand: CAND_N paths), mapped
 * by (A, t) into the cut frame; a candidate equal to the chosen path, to MO's or to an
 * earlier candidate is left out (it would give the same model). */
static mg_status keep_candidates(gcut *G, const mg_shape *cand, const double A[2][2], mg_vec2 t, long slice,
                                 mg_error *err)
{
    G->slice = slice;
    mg_status st = opt_shape_xform(&cand[CAND_MO], A, t, &G->mo, err);
    for (int k = 0; k < OPT_ALT_N && st == MG_OK; k++) {
        mg_shape_free(&G->alt[k]);
        /* a cut with a seed: its seed is MO's baseline path there */
        const mg_shape *src = k == OPT_ALT_SEED ? (G->has_seed ? &cand[CAND_MO] : NULL) : &cand[k];
        if (!src || src->n == 0)
            continue;
        st = opt_shape_xform(src, A, t, &G->alt[k], err);
        bool dup = st == MG_OK && (mg_shape_identical(&G->alt[k], &G->opt) || (!G->has_seed && mg_shape_identical(&G->alt[k], &G->mo)));
        for (int q = 0; q < k && !dup; q++)
            dup = mg_shape_identical(&G->alt[k], &G->alt[q]);
        if (dup)
            mg_shape_free(&G->alt[k]);
    }
    return st;
}

static mg_status optimise_group(mg_joint *work, const mg_joint *j, const mg_eval *abare, gcut *gc, size_t ng,
                                long gi, size_t ngroups, double r, bool odf, const mg_opt_options *o,
                                mg_joint_opt_report *R, mg_error *err)
{
    mg_status st = MG_OK;
    mg_vec3 nh = {0, 0, 0};
    size_t first = 0;
    for (size_t g = 0; g < ng; g++)
        if (gc[g].group == gi) {
            nh = gc[g].n;
            first = g;
            break;
        }
    mg_joint *wo = mg_joint_clone(work);
    if (!wo)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_eval *aw = NULL, *af = NULL;
    unsigned char *bits = NULL;
    size_t *order = NULL, *rep = NULL, *cnt = NULL;
    st = mg_eval_new(work, r, MG_CUTS_OPENED, 0.0, &aw, err);
    if (st != MG_OK)
        goto out;
    drop_group_cuts(wo, gc, ng, gi);
    st = mg_eval_new(wo, r, MG_CUTS_OPENED, 0.0, &af, err);
    if (st != MG_OK)
        goto out;

    /* extent along n and of every cut prism */
    double smin = HUGE_VAL, smax = -HUGE_VAL;
    double *elo = calloc(ng + 1, sizeof *elo), *ehi = calloc(ng + 1, sizeof *ehi);
    if (!elo || !ehi) {
        free(elo);
        free(ehi);
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto out;
    }
    for (size_t k = 0; k < j->nparts; k++) {
        mg_vec3 lo, hi;
        mg_stock_bbox(&work->parts[k].stock, &lo, &hi);
        double plo = HUGE_VAL, phi = -HUGE_VAL;
        for (int c = 0; c < 8; c++) {
            mg_vec3 q = {c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z};
            double s = dot3(q, nh);
            plo = fmin(plo, s);
            phi = fmax(phi, s);
        }
        smin = fmin(smin, plo);
        smax = fmax(smax, phi);
        for (size_t g = 0; g < ng; g++) {
            if (gc[g].part != k)
                continue;
            const mg_prism *pr = &aw->parts[k].cuts[gc[g].cut];
            double zhi = isfinite(pr->zhi) ? pr->zhi : pr->zlo + 1e4;
            double lo2 = HUGE_VAL, hi2 = -HUGE_VAL;
            /* a cut whose opening is empty (thinner than the bit) spans its design */
            mg_bbox2 pb = pr->shape.n ? pr->bbox : mg_shape_bbox(&gc[g].design);
            for (int c = 0; c < 8; c++) {
                double x = c & 1 ? pb.maxx : pb.minx, y = c & 2 ? pb.maxy : pb.miny;
                double z = c & 4 ? zhi : pr->zlo;
                mg_vec3 q = mg_frame_to_world(&pr->frame, x, y, z);
                double s = dot3(q, nh);
                lo2 = fmin(lo2, s);
                hi2 = fmax(hi2, s);
            }
            elo[g] = fmax(lo2, plo);
            ehi[g] = fmin(hi2, phi);
        }
    }
    if (!(smax > smin)) {
        free(elo);
        free(ehi);
        goto out;
    }
    size_t np = (size_t)ceil((smax - smin) / SLICE_STEP);
    if (np > 4000)
        np = 4000;
    double step = (smax - smin) / (double)np;
    bits = calloc(np * ng + 1, 1);
    order = calloc(np + 1, sizeof *order);
    if (!bits || !order) {
        free(elo);
        free(ehi);
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto out;
    }
    for (size_t k = 0; k < np; k++) {
        double s = smin + ((double)k + 0.5) * step;
        for (size_t g = 0; g < ng; g++) {
            bool in;
            if (gc[g].group == gi) {
                double zeta = s * dot3(nh, gc[g].n) - dot3(gc[g].frame.origin, gc[g].n);
                in = zeta >= -gc[g].depth && s >= elo[g] && s <= ehi[g];
            } else {
                in = s >= elo[g] && s <= ehi[g];
            }
            bits[k * ng + g] = in ? 1 : 0;
        }
    }
    free(elo);
    free(ehi);
    /* unique signatures with an aligned cut, in plane order; representative = middle of
     * the longest run; weight = planes x step */
    size_t nsig = 0;
    rep = calloc(np + 1, sizeof *rep);
    cnt = calloc(np + 1, sizeof *cnt);
    size_t *bestrun = calloc(np + 1, sizeof *bestrun);
    if (!rep || !cnt || !bestrun) {
        free(bestrun);
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto out;
    }
    for (size_t k = 0; k < np; k++) {
        bool any = false;
        for (size_t g = 0; g < ng; g++)
            if (gc[g].group == gi && bits[k * ng + g])
                any = true;
        if (!any)
            continue;
        size_t s = 0;
        while (s < nsig && memcmp(&bits[rep[s] * ng], &bits[k * ng], ng) != 0)
            s++;
        if (s == nsig) {
            rep[nsig] = k;
            cnt[nsig] = 0;
            bestrun[nsig] = 0;
            nsig++;
        }
        cnt[s]++;
        /* run length ending at k */
        size_t run = 1;
        while (run <= k && memcmp(&bits[(k - run) * ng], &bits[k * ng], ng) == 0)
            run++;
        if (run > bestrun[s]) {
            bestrun[s] = run;
            rep[s] = k - (run - 1) / 2; /* middle of the run so far (rounded towards its start) */
        }
    }
    free(bestrun);
    /* heaviest first (stable) */
    for (size_t s = 0; s < nsig; s++)
        order[s] = s;
    for (size_t a = 1; a < nsig; a++)
        for (size_t b = a; b > 0 && cnt[order[b]] > cnt[order[b - 1]]; b--) {
            size_t tmp = order[b];
            order[b] = order[b - 1];
            order[b - 1] = tmp;
        }

    for (size_t oi = 0; oi < nsig; oi++) {
        size_t s = order[oi];
        size_t k = rep[s];
        double sh = smin + ((double)k + 0.5) * step;
        const mg_frame *ref = &gc[first].frame;
        for (size_t g = 0; g < ng; g++)
            if (gc[g].group == gi && bits[k * ng + g]) {
                ref = &gc[g].frame;
                break;
            }
        mg_frame plane = *ref;
        plane.origin = axpy3(ref->origin, sh - dot3(ref->origin, nh), nh);
        mg_slice_problem P;
        memset(&P, 0, sizeof P);
        P.nparts = j->nparts;
        P.parts = calloc(j->nparts + 1, sizeof *P.parts);
        P.cuts = calloc(ng + 1, sizeof *P.cuts);
        P.weight = (double)cnt[s] * step;
        size_t *gid = calloc(ng + 1, sizeof *gid);
        if (!P.parts || !P.cuts || !gid) {
            free(gid);
            mg_slice_problem_free(&P);
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            goto out;
        }
        mg_slice_problem M; /* the slice's baseline (below) */
        memset(&M, 0, sizeof M);
        size_t nonempty = 0;
        for (size_t p = 0; p < j->nparts && st == MG_OK; p++) {
            st = mg_eval_part_section(&af->parts[p], &plane, 1e-3, &P.parts[p].fixed, err);
            if (st == MG_OK && P.parts[p].fixed.n)
                nonempty++;
        }
        bool anyvar = false;
        for (size_t g = 0; g < ng && st == MG_OK; g++) {
            if (gc[g].group != gi || !bits[k * ng + g])
                continue;
            double B[2][2];
            mg_vec2 tb;
            cut_to_slice(&plane, &gc[g].frame, B, &tb);
            mg_slice_cut *c = &P.cuts[P.ncuts];
            c->part = gc[g].part;
            c->radius = gc[g].radius;
            st = opt_shape_xform(&gc[g].design, B, tb, &c->design, err);
            if (st == MG_OK && gc[g].done) {
                st = opt_shape_xform(&gc[g].opt, B, tb, &c->path, err);
                c->frozen = true;
            }
            if (!gc[g].done)
                anyvar = true;
            gid[P.ncuts++] = g;
        }
        if (st == MG_OK && anyvar && nonempty >= 2) {
            st = odf ? mg_slice_init_odf(&P, o, err) : mg_slice_init_mo(&P, o, err);
            for (size_t i = 0; i < P.ncuts && st == MG_OK; i++)
                if (!P.cuts[i].frozen && gc[gid[i]].has_seed)
                    st = seed_path(&gc[gid[i]], &plane, &P.cuts[i], err);
            for (size_t i = 0; i < P.ncuts && st == MG_OK; i++)
                if (!P.cuts[i].frozen && P.cuts[i].path.n == 0) {
                    /* thinner than the bit: nothing to optimise. Frozen at the path of
                     * its millable part with the bit also moving in the air around the
                     * stock (air_path), or at nothing */
                    P.cuts[i].frozen = true;
                    gcut *G = &gc[gid[i]];
                    mg_shape ap = {0};
                    st = air_path(abare, G->part, &plane, &P.cuts[i].design, P.cuts[i].radius, &ap, err);
                    if (st == MG_OK && ap.n) {
                        double A[2][2];
                        mg_vec2 t;
                        opt_frame_map(&plane, &G->frame, A, &t);
                        mg_shape_free(&G->opt);
                        st = opt_shape_xform(&ap, A, t, &G->opt, err);
                        G->done = st == MG_OK;
                        mg_shape_free(&P.cuts[i].path);
                        P.cuts[i].path = ap;
                        ap = (mg_shape){0};
                    }
                    mg_shape_free(&ap);
                }
            double ov0 = 0, gp0 = 0, ov1 = 0, gp1 = 0, mo_loss = 0;
            /* the candidates the joint guard judges again in 3D, slice frame: per cut
             * OPT_ALT_N paths, then MO's (CAND_MO) */
            mg_shape *cand = calloc(P.ncuts * CAND_N + 1, sizeof *cand);
            if (!cand)
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            /* the baselines of this slice, paths at the full radius: MO, and with the ODF
             * initialisation also ODF itself; the better one (slice V) is the guard */
            if (st == MG_OK)
                st = slice_baseline(&P, gc, gid, &plane, o, false, &M, &ov0, &gp0, &mo_loss, err);
            if (st == MG_OK)
                st = copy_paths(&M, cand, CAND_MO, err);
            if (st == MG_OK && odf && !o->refine) {
                mg_slice_problem Q;
                double ovq = 0, gpq = 0, lq = 0;
                st = slice_baseline(&P, gc, gid, &plane, o, true, &Q, &ovq, &gpq, &lq, err);
                if (st == MG_OK)
                    st = copy_paths(&Q, cand, OPT_ALT_ODF, err);
                if (st == MG_OK && ovq + gpq < ov0 + gp0) {
                    mg_slice_problem_free(&M);
                    M = Q;
                    ov0 = ovq;
                    gp0 = gpq;
                    mo_loss = lq;
                    R->nslices_odf_baseline++;
                } else {
                    mg_slice_problem_free(&Q);
                }
            }
            if (st == MG_OK)
                R->loss_before += mo_loss;
            prog_wrap pw;
            mg_opt_options oo = *o;
            if (o->progress) {
                pw.fn = o->progress;
                pw.user = o->progress_user;
                snprintf(pw.label, sizeof pw.label, "direction %ld/%zu slice %zu/%zu", gi + 1, ngroups, oi + 1,
                         nsig);
                oo.progress = prog_cb;
                oo.progress_user = &pw;
            }
            mg_opt_report orep;
            if (st == MG_OK)
                st = mg_slice_optimize(&P, &oo, &orep, err);
            if (st == MG_OK)
                st = mg_slice_violation(&P, 0.1, &ov1, &gp1, err);
            bool ramped = o->r_start > 0.0 && o->r_start < 1.0 && !o->refine;
            if (st == MG_OK)
                st = copy_paths(&P, cand, OPT_ALT_DESCENT, err);
            bool lost = ov1 + gp1 > ov0 + gp0;
            if (st == MG_OK && ramped && (lost || odf)) {
                /* the descent with the gradual radius ended worse than its baseline: once
                 * more from the baseline's paths at the target radius (docs/optimize.md §2
                 * step 6; the start is a candidate of the selection, so this gives back at
                 * most the baseline's V). With the ODF initialisation the restart also runs
                 * where the ramped descent won, as a candidate of the joint guard only */
                mg_shape *rp = calloc(P.ncuts + 1, sizeof *rp);
                mg_opt_report qrep;
                st = rp ? restart_at_baseline(&P, &M, &oo, lost, lost ? &orep : &qrep, &ov1, &gp1, rp, err)
                        : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                for (size_t i = 0; rp && i < P.ncuts; i++)
                    cand[i * CAND_N + OPT_ALT_RESTART] = rp[i];
                free(rp);
                R->nslices_restarted += lost;
            }
            if (st == MG_OK) {
                /* never worse than MO on this slice: otherwise keep the MO mill paths */
                /* with the refinement the start is the flip result, which fits: a slice may
                 * trade a little V (OPT_REFINE_SLACK mm^3 of this slice set) for design material,
                 * the fit of the whole result is checked afterwards (flip_refine) */
                double slack = o->refine ? OPT_REFINE_SLACK / P.weight : 0.0;
                bool keep_mo = ov1 + gp1 > ov0 + gp0 + slack;
                R->loss_after += keep_mo ? mo_loss : orep.final.total;
                R->overlap_before += ov0 * P.weight;
                R->gap_before += gp0 * P.weight;
                R->overlap_after += (keep_mo ? ov0 : ov1) * P.weight;
                R->gap_after += (keep_mo ? gp0 : gp1) * P.weight;
                R->nslices++;
                if (keep_mo)
                    R->nslices_kept_mo++;
                for (size_t i = 0; i < P.ncuts && st == MG_OK; i++) {
                    if (P.cuts[i].frozen)
                        continue;
                    gcut *G = &gc[gid[i]];
                    mg_shape_free(&G->opt);
                    /* kept at the baseline: its path (MO's, a seeded cut's seed, or ODF's) */
                    double A[2][2];
                    mg_vec2 t;
                    opt_frame_map(&plane, &G->frame, A, &t);
                    st = opt_shape_xform(keep_mo ? &M.cuts[i].path : &P.cuts[i].path, A, t, &G->opt, err);
                    G->done = st == MG_OK;
                    if (G->done && !keep_mo)
                        R->ncuts_optimised++;
                    if (st == MG_OK)
                        st = keep_candidates(G, &cand[i * CAND_N], A, t, (long)R->nslices - 1, err);
                }
            }
            for (size_t i = 0; cand && i < P.ncuts * CAND_N; i++)
                mg_shape_free(&cand[i]);
            free(cand);
        }
        free(gid);
        mg_slice_problem_free(&M);
        mg_slice_problem_free(&P);
        if (st != MG_OK)
            goto out;
    }
    /* write the group's results into the working joint */
    for (size_t g = 0; g < ng; g++) {
        if (gc[g].group != gi || !gc[g].done)
            continue;
        mg_csg *prof = opt_dilated_profile(&gc[g].opt, gc[g].radius);
        if (!prof) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            goto out;
        }
        mg_cut *c = &work->parts[gc[g].part].cuts[gc[g].cut];
        mg_csg_free(c->profile);
        c->profile = prof;
    }
out:
    free(bits);
    free(order);
    free(rep);
    free(cnt);
    mg_eval_free(aw);
    mg_eval_free(af);
    mg_joint_free(wo);
    return st;
}

const char *mg_opt_method_name(mg_opt_method m)
{
    switch (m) {
    case MG_OPT_FLIP: return "flip";
    case MG_OPT_GRADIENT_MO: return "mo";
    case MG_OPT_GRADIENT_ODF: return "odf";
    }
    return "?";
}

bool mg_opt_method_parse(const char *s, mg_opt_method *out)
{
    for (int m = MG_OPT_FLIP; m <= MG_OPT_GRADIENT_ODF; m++)
        if (s && !strcmp(s, mg_opt_method_name((mg_opt_method)m))) {
            *out = (mg_opt_method)m;
            return true;
        }
    return false;
}

/* The design plus the cuts the flip stage adds on mating parts (opt_flip, flip.c), seeded
 * from the residual that opening leaves: the gradient method then optimises them with the
 * rest (docs/optimize.md §2, step 0). *out = NULL when none was added. */
static mg_status seeded_joint(const mg_joint *j, double r, const mg_opt_options *o, mg_joint **out, mg_error *err)
{
    *out = NULL;
    mg_joint *fl = mg_joint_clone(j), *aug = mg_joint_clone(j);
    if (!fl || !aug) {
        mg_joint_free(fl);
        mg_joint_free(aug);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    opt_flip_report frep;
    mg_opt_options fo = *o;
    fo.progress = NULL;
    mg_status st = opt_flip(j, r, &fo, false, fl, &frep, err);
    size_t added = 0;
    for (size_t k = 0; k < j->nparts && st == MG_OK; k++)
        for (size_t c = j->parts[k].ncuts; c < fl->parts[k].ncuts && st == MG_OK; c++) {
            const mg_cut *nc = &fl->parts[k].cuts[c];
            mg_csg *prof = mg_csg_clone(nc->profile);
            if (!prof) {
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                break;
            }
            st = mg_part_add_cut(&aug->parts[k], &nc->frame, nc->depth, nc->radius, nc->name, prof, err);
            added++;
        }
    mg_joint_free(fl);
    if (st != MG_OK || added == 0) {
        mg_joint_free(aug);
        return st;
    }
    *out = aug;
    return MG_OK;
}

static mg_status gradient_run(const mg_joint *j0, const mg_joint *s, bool seed_all, double r, bool odf,
                              const mg_opt_options *o, mg_joint **out, opt_guard_alts *alts,
                              mg_joint_opt_report *rep, mg_error *err);

/* The exact metrics (as written, millable) and the assembly check of a model against the
 * design j; *fits: assembles, millable and V < tau. */
static mg_status fit_of(const mg_joint *model, const mg_joint *j, double r, mg_model_eval *ev, bool *fits,
                        mg_error *err)
{
    mg_eval *design = NULL;
    mg_status st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, err);
    mg_coupling_opts co = mg_coupling_opts_default();
    if (st == MG_OK)
        st = mg_evaluate_model(model, design, r, &co, true, ev, err);
    mg_assembly_report as;
    if (st == MG_OK)
        st = mg_assembly_check(model, NULL, &as, err);
    if (st == MG_OK)
        *fits = as.ok && ev->coupled && ev->millable;
    mg_eval_free(design);
    return st;
}

/* Reverse the first n cuts of part p in place (the cuts after them stay). */
static void reverse_cuts(mg_part *p, size_t n)
{
    for (size_t a = 0, b = n; a + 1 < b; a++, b--) {
        mg_cut t = p->cuts[a];
        p->cuts[a] = p->cuts[b - 1];
        p->cuts[b - 1] = t;
    }
}

/* Reverse the order of j's parts in place; the states' moves follow their parts. */
static void reverse_parts(mg_joint *j)
{
    size_t n = j->nparts;
    for (size_t a = 0, b = n; a + 1 < b; a++, b--) {
        mg_part t = j->parts[a];
        j->parts[a] = j->parts[b - 1];
        j->parts[b - 1] = t;
    }
    for (size_t s = 0; s < j->nstates; s++)
        for (size_t m = 0; m < j->states[s].nmoves; m++)
            j->states[s].moves[m].part = n - 1 - j->states[s].moves[m].part;
}

/* The flip method's sweeps visit the cuts in file order, and the first cut that can
 * take an overlap takes it: which part gives up its design material there (costing D
 * twice the overlap) and which loses its residual (D falls) follows that order. One
 * refinement candidate: the flip method (with its fit loop) run on j with its parts
 * reversed (rev_parts) and/or every part's cuts reversed (rev_cuts), written back in j's
 * order (new cuts after the design's, as always). NULL in *out when it does not fit. */
static mg_status flip_reordered(const mg_joint *j, double r, const mg_opt_options *o, bool rev_parts, bool rev_cuts,
                                mg_joint **out, mg_error *err)
{
    *out = NULL;
    mg_joint *p = mg_joint_clone(j);
    if (!p)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0; k < p->nparts && rev_cuts; k++)
        reverse_cuts(&p->parts[k], p->parts[k].ncuts);
    if (rev_parts)
        reverse_parts(p);
    mg_joint_opt_report R;
    memset(&R, 0, sizeof R);
    mg_joint *g = NULL;
    mg_status st = opt_fit(p, r, o, &g, &R, err);
    mg_joint_free(p);
    if (st != MG_OK || !R.fits) {
        mg_joint_free(g);
        return st;
    }
    if (rev_parts)
        reverse_parts(g);
    for (size_t k = 0; k < g->nparts && rev_cuts; k++)
        reverse_cuts(&g->parts[k], j->parts[k].ncuts);
    *out = g;
    return MG_OK;
}

/* Whether candidate g (a model of j) fits, locks where the flip result did (must_lock)
 * and has a D below the best's (bev->deviation): then it replaces *best (taken; *g
 * becomes NULL) and *bev gets its metrics. */
#define REFINE_D_EPS 0.01 /* mm^3: a candidate must lower D by more than this */

static mg_status refine_take(const mg_joint *j, double r, bool must_lock, mg_joint **g, mg_joint **best,
                             mg_model_eval *bev, mg_error *err)
{
    mg_model_eval ev;
    bool fits = false;
    mg_status st = fit_of(*g, j, r, &ev, &fits, err);
    bool lower = st == MG_OK && fits && ev.deviation < bev->deviation - REFINE_D_EPS;
    if (lower && must_lock) {
        opt_lock_ctx lk;
        opt_lock_ctx_init(&lk, j);
        opt_lock l;
        st = opt_lock_test(&lk, *g, &l, err);
        lower = st == MG_OK && l.locks;
        opt_lock_ctx_free(&lk);
    }
    if (lower) {
        mg_joint_free(*best);
        *best = *g;
        *g = NULL;
        *bev = ev;
    }
    return st;
}

/* --refine (docs/optimize.md §2.2): the flip result that fits, then candidates that may
 * fit with less D: the flip method in the other sweep orders and without new cuts
 * (flip_reordered), then, with o->refine_gradient, the gradient losses from the best so
 * far (every path starts from its region, at the target radius). A candidate is kept only when it fits (millable as written, the assembly
 * check, V < tau; locks where the flip result does) and its D is lower; otherwise the flip
 * result stays. rep->refine_* hold V and D before and after. */
static mg_status flip_refine(const mg_joint *j, double r, const mg_opt_options *o, mg_joint **out,
                             mg_joint_opt_report *rep, mg_error *err)
{
    mg_joint_opt_report R;
    memset(&R, 0, sizeof R);
    mg_status st = opt_fit(j, r, o, out, &R, err);
    if (st != MG_OK)
        return st;
    R.refine_V0 = R.refine_V1 = R.fit_violation;
    R.refine_D0 = R.refine_D1 = R.fit_deviation;
    snprintf(R.refine_from, sizeof R.refine_from, "%s", "flip");
    if (R.fits) {
        static const struct {
            bool parts, cuts, no_new;
            const char *name;
        } orders[] = {{true, false, false, "parts reversed"},
                      {true, true, false, "parts and cuts reversed"},
                      {false, true, false, "cuts reversed"},
                      {false, false, true, "no new cuts"},
                      {true, false, true, "no new cuts, parts reversed"},
                      {true, true, true, "no new cuts, parts and cuts reversed"},
                      {false, true, true, "no new cuts, cuts reversed"}};
        R.refine_tried = true;
        mg_opt_options ro = *o;
        mg_model_eval bev = {.overlap = R.fit_overlap, .gap = R.fit_gap, .violation = R.fit_violation,
                             .deviation = R.fit_deviation};
        mg_joint *best = NULL, *g = NULL;
        for (size_t i = 0; i < sizeof orders / sizeof orders[0] && st == MG_OK; i++) {
            if ((orders[i].parts && j->nparts < 2) || (orders[i].no_new && (o->no_new_cuts || R.flip_new_cuts == 0)))
                continue;
            R.refine_candidates++;
            ro.no_new_cuts = o->no_new_cuts || orders[i].no_new;
            st = flip_reordered(j, r, &ro, orders[i].parts, orders[i].cuts, &g, err);
            ro.no_new_cuts = o->no_new_cuts;
            if (st == MG_OK && g) {
                st = refine_take(j, r, R.locks, &g, &best, &bev, err);
                if (best && !g && st == MG_OK)
                    snprintf(R.refine_from, sizeof R.refine_from, "%s", orders[i].name);
            }
            mg_joint_free(g);
            g = NULL;
        }
        if (st == MG_OK && o->refine_gradient) {
            ro.r_start = 1.0; /* the flip result is made for the target radius */
            mg_joint_opt_report GR;
            R.refine_candidates++;
            st = gradient_run(j, best ? best : *out, true, r, false, &ro, &g, NULL, &GR, err);
            if (st == MG_OK) {
                bool had = best != NULL;
                mg_joint *prev = best;
                st = refine_take(j, r, R.locks, &g, &best, &bev, err);
                if (st == MG_OK && best != prev)
                    snprintf(R.refine_from, sizeof R.refine_from, "%s", had ? "reordered, then gradient" : "gradient");
            }
            mg_joint_free(g);
        }
        if (st != MG_OK) {
            mg_joint_free(best);
            mg_joint_free(*out);
            *out = NULL;
            return st;
        }
        R.refine_V1 = bev.violation;
        R.refine_D1 = bev.deviation;
        if (best) {
            mg_joint_free(*out);
            *out = best;
            R.refined = true;
            R.fit_overlap = bev.overlap;
            R.fit_gap = bev.gap;
            R.fit_violation = bev.violation;
            R.fit_deviation = bev.deviation;
        }
    }
    if (rep)
        *rep = R;
    return MG_OK;
}

mg_status mg_joint_optimize(const mg_joint *j, double r, mg_opt_method method, const mg_opt_options *o,
                            mg_joint **out, mg_joint_opt_report *rep, mg_error *err)
{
    *out = NULL;
    mg_opt_options def;
    if (!o) {
        mg_opt_options_default(&def);
        o = &def;
    }
    if (!(r > 0.0) || !isfinite(r))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "tool radius must be a positive number (got %g)", r);
    if (method != MG_OPT_FLIP && method != MG_OPT_GRADIENT_MO && method != MG_OPT_GRADIENT_ODF)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown optimisation method %d (expected flip, mo or odf)",
                       (int)method);
    if (method == MG_OPT_FLIP)
        return o->refine ? flip_refine(j, r, o, out, rep, err) : opt_fit(j, r, o, out, rep, err);
    mg_joint *seeded = NULL;
    if (!o->no_new_cuts) {
        mg_status s0 = seeded_joint(j, r, o, &seeded, err);
        if (s0 != MG_OK)
            return s0;
    }
    mg_joint_opt_report R;
    memset(&R, 0, sizeof R);
    opt_guard_alts alts;
    memset(&alts, 0, sizeof alts);
    mg_status st = gradient_run(j, seeded, false, r, method == MG_OPT_GRADIENT_ODF, o, out, &alts, &R, err);
    mg_joint_free(seeded);
    /* never worse than MO on the joint, nor than the slice stage's other candidates: the
     * exact 3D V decides, per cut (joint_guard.c) */
    if (st == MG_OK && !o->no_joint_guard)
        st = opt_joint_guard(j, r, method == MG_OPT_GRADIENT_ODF, &alts, o->memo, out, &R, err);
    opt_guard_alts_free(&alts);
    if (st != MG_OK) {
        mg_joint_free(*out);
        *out = NULL;
    }
    if (st == MG_OK && rep)
        *rep = R;
    return st;
}

/* A design cut's air opening (air_open) as a candidate profile, NULL when there is none
 * or it is MO's open(f, r). */
static mg_status air_candidate(const mg_eval *abare, const gcut *G, mg_csg **out, mg_error *err)
{
    *out = NULL;
    if (!G->done || G->seeded || !(G->radius > 0.0) || G->design.n == 0)
        return MG_OK; /* a cut the optimiser did not write has its air opening already */
    mg_shape P = {0}, O = {0};
    mg_status st = air_open(abare, G, &P, err);
    if (st == MG_OK && P.n)
        st = mg_shape_open(&G->design, G->radius, &O, err);
    if (st == MG_OK && P.n && !mg_shape_identical(&P, &O)) {
        *out = shape_csg(&P);
        if (!*out)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    mg_shape_free(&P);
    mg_shape_free(&O);
    return st;
}

/* The slice stage's other candidates as profiles (dilate(path, r_i)) for the joint guard,
 * and every design cut's air opening; gc is in the model's cut order (part by part). */
static mg_status guard_alts(const mg_eval *abare, const gcut *gc, size_t ng, opt_guard_alts *a, mg_error *err)
{
    a->n = ng;
    a->alt = calloc(ng * OPT_ALT_N + 1, sizeof *a->alt);
    a->slice = calloc(ng + 1, sizeof *a->slice);
    if (!a->alt || !a->slice)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t g = 0; g < ng; g++) {
        a->slice[g] = gc[g].done ? gc[g].slice : -1;
        for (int k = 0; k < OPT_ALT_N && gc[g].done; k++) {
            if (gc[g].alt[k].n == 0)
                continue;
            mg_csg *p = opt_dilated_profile(&gc[g].alt[k], gc[g].radius);
            if (!p)
                return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            a->alt[g * OPT_ALT_N + (size_t)k] = p;
        }
        mg_status st = air_candidate(abare, &gc[g], &a->alt[g * OPT_ALT_N + OPT_ALT_AIR], err);
        if (st != MG_OK)
            return st;
    }
    return MG_OK;
}

/* The gradient method on the design j0 (its cuts' profiles are the targets). s (may be
 * NULL) is j0 with cuts added on mating parts (their paths start from their regions
 * there); with seed_all, every cut's path starts from its region in s (the refinement). */
static mg_status gradient_run(const mg_joint *j0, const mg_joint *s, bool seed_all, double r, bool odf,
                              const mg_opt_options *o, mg_joint **out, opt_guard_alts *alts,
                              mg_joint_opt_report *rep, mg_error *err)
{
    *out = NULL;
    const mg_joint *j = s ? s : j0;
    mg_joint_opt_report R;
    memset(&R, 0, sizeof R);
    size_t ng = 0;
    for (size_t k = 0; k < j->nparts; k++)
        ng += j->parts[k].ncuts;
    gcut *gc = calloc(ng + 1, sizeof *gc);
    if (!gc)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_status st = MG_OK;
    size_t g = 0;
    for (size_t k = 0; k < j->nparts && st == MG_OK; k++)
        for (size_t c = 0; c < j->parts[k].ncuts && st == MG_OK; c++, g++) {
            const mg_cut *cut = &j->parts[k].cuts[c];
            gc[g].part = k;
            gc[g].cut = c;
            gc[g].frame = cut->frame;
            gc[g].n = unit3(cut->frame.n);
            gc[g].depth = cut->depth;
            gc[g].radius = mg_cut_radius(j, cut, r);
            gc[g].group = -1;
            gc[g].slice = -1;
            gc[g].seeded = c >= j0->parts[k].ncuts;
            gc[g].has_seed = gc[g].seeded || (seed_all && s);
            if (!gc[g].seeded)
                st = mg_csg_eval(j0->parts[k].cuts[c].profile, &gc[g].design, err);
            if (st == MG_OK && gc[g].has_seed)
                st = mg_csg_eval(cut->profile, &gc[g].seed, err);
        }
    long ngroups = 0;
    for (size_t a = 0; a < ng && st == MG_OK; a++) {
        if (gc[a].group >= 0)
            continue;
        gc[a].group = ngroups;
        for (size_t b = a + 1; b < ng; b++)
            if (gc[b].group < 0 && fabs(dot3(gc[a].n, gc[b].n)) > 1.0 - 1e-9)
                gc[b].group = ngroups;
        ngroups++;
    }
    mg_joint *work = st == MG_OK ? mg_joint_clone(j) : NULL;
    if (st == MG_OK && !work)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_joint *bare = NULL;
    mg_eval *abare = NULL;
    if (st == MG_OK) {
        /* the joint with no cuts: stock sections for cuts thinner than the bit */
        bare = mg_joint_clone(j);
        if (!bare)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        for (size_t k = 0; bare && k < bare->nparts; k++) {
            for (size_t q = 0; q < bare->parts[k].ncuts; q++) {
                free(bare->parts[k].cuts[q].name);
                mg_csg_free(bare->parts[k].cuts[q].profile);
            }
            bare->parts[k].ncuts = 0;
        }
        if (st == MG_OK)
            st = mg_eval_new(bare, r, MG_CUTS_OPENED, 0.0, &abare, err);
    }
    for (long gi = 0; gi < ngroups && st == MG_OK; gi++)
        st = optimise_group(work, j, abare, gc, ng, gi, (size_t)ngroups, r, odf, o, &R, err);
    /* every cut the optimiser did not write (in no slice with two parts) would keep its
     * design profile, which need not be millable as written: write its air opening
     * (air_open), or else open(profile, r_i), what MO mills */
    for (size_t a = 0; a < ng && st == MG_OK; a++) {
        mg_cut *c = &work->parts[gc[a].part].cuts[gc[a].cut];
        if (gc[a].done || gc[a].has_seed || !(gc[a].radius > 0.0) || !c->profile)
            continue; /* a cut with a seed keeps its region (r-open as the flip stage wrote it) */
        mg_shape P = {0};
        st = air_open(abare, &gc[a], &P, err);
        mg_csg *np = st == MG_OK && P.n ? shape_csg(&P) : NULL;
        mg_shape_free(&P);
        if (np) {
            mg_csg_free(c->profile);
            c->profile = np;
        } else if (st == MG_OK) {
            st = mg_cut_wrap_open(c, gc[a].radius, err);
        }
    }
    if (st == MG_OK && alts)
        st = guard_alts(abare, gc, ng, alts, err);
    mg_eval_free(abare);
    mg_joint_free(bare);
    for (size_t a = 0; a < ng; a++) {
        mg_shape_free(&gc[a].design);
        mg_shape_free(&gc[a].opt);
        mg_shape_free(&gc[a].seed);
        mg_shape_free(&gc[a].mo);
        for (int k = 0; k < OPT_ALT_N; k++)
            mg_shape_free(&gc[a].alt[k]);
    }
    free(gc);
    if (st != MG_OK) {
        mg_joint_free(work);
        return st;
    }
    work->tool_radius = r; /* the output is made for this bit: check/mesh default to it */
    *out = work;
    if (rep)
        *rep = R;
    return MG_OK;
}
