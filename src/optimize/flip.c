/* The flip-open stage: maximal millable cuts that open no gap (docs/optimize.md).
 *
 * Start from MO (every cut removes C_i = open(f_i, r_i), so every part holds at least its
 * design and the only violation is overlap). Then, cut by cut (Gauss-Seidel), grow C_i to
 *        C_i' = C_i ∪ open(W_i - U_i, r_i)
 * where W_i = dilate(f_i, 2 r_i) keeps the cut near its design and U_i, the "unsafe"
 * region, is the union over heights h along the cut's normal (from its floor to the top
 * of its part) of the places where part k (without cut i) holds material that no other
 * part holds:  U_i = ∪_h (K_h - O_h). Removing anything outside U_i from part k either
 * removes nothing (k holds no material there) or removes material another part also
 * holds (an overlap), so the gap stays zero and the overlap can only shrink; a union of
 * r-open sets is r-open, so every C_i' is millable as written, and since C_i' is a prism
 * from the tool side (z >= -depth) the tool never passes through kept material.
 *
 * Pass 1 also forbids removing part k's own design material (U_i gets K_h ∩ D_h): it
 * only resolves overlaps the bit can reach through the air or through the cut's own
 * residual. Later passes allow it (the "flip": the part that owns the material by
 * design gives it up because the other part cannot remove its residual), as ODF does,
 * but only where the result stays millable. Heights: every 0.5 mm, plus just above and
 * below every height where a section can change (floors of parallel cuts, extents of
 * the others), so thin layers are not missed. */
#include "migumi/analysis.h"
#include "migumi/vec.h"
#include "optimize/flip.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FLIP_STEP 0.5     /* mm between sampled heights */
#define FLIP_EVENT 2e-4   /* mm: samples this far either side of an event height */
#define FLIP_PASSES 4     /* pass 1 (no own design) + up to 3 flip passes */
#define FLIP_FLAT 1e-2    /* mm: chord error of arcs flattened in oblique sections */

static mg_frame world_frame(const mg_eval_part *p, const mg_frame *f) { return mg_frame_xform(&p->place, f); }

typedef struct hlist {
    double *h;
    size_t n, cap;
} hlist;

static mg_status hpush(hlist *l, double h, mg_error *err)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 64;
        double *nh = realloc(l->h, nc * sizeof *nh);
        if (!nh)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        l->h = nh;
        l->cap = nc;
    }
    l->h[l->n++] = h;
    return MG_OK;
}

/* Samples just above and below the event height h (the height of point q along (o, n)),
 * where they fall inside (lo, hi). */
static mg_status push_event(hlist *l, mg_vec3 q, mg_vec3 o, mg_vec3 n, double lo, double hi, mg_error *err)
{
    double h = mg_v3_dot(mg_v3_sub(q, o), n);
    for (int s = -1; s <= 1; s += 2)
        if (h + s * FLIP_EVENT > lo && h + s * FLIP_EVENT < hi) {
            mg_status st = hpush(l, h + s * FLIP_EVENT, err);
            if (st)
                return st;
        }
    return MG_OK;
}

/* Projections onto the line (o, n) of the corners of a prism's 3D box (z clipped to the
 * part's box): the heights where the prism can start or stop meeting a plane. A prism
 * parallel to n has only its floor and top as events. */
static mg_status prism_events(const mg_eval_part *p, const mg_prism *pr, mg_vec3 o, mg_vec3 n, double lo, double hi,
                              hlist *l, mg_error *err)
{
    if (pr->shape.n == 0)
        return MG_OK;
    mg_frame w = world_frame(p, &pr->frame);
    double span = mg_v3_dot(mg_v3_sub(p->hi, p->lo), (mg_vec3){1, 1, 1}) + 1.0;
    double zhi = isfinite(pr->zhi) ? pr->zhi : pr->zlo + span;
    bool parallel = fabs(mg_v3_dot(w.n, n)) > 1.0 - 1e-9;
    mg_status st = MG_OK;
    for (int c = 0; c < (parallel ? 2 : 8) && !st; c++) {
        double x = parallel ? 0.0 : (c & 1 ? pr->bbox.maxx : pr->bbox.minx);
        double y = parallel ? 0.0 : (c & 2 ? pr->bbox.maxy : pr->bbox.miny);
        double z = (parallel ? c & 1 : c & 4) ? zhi : pr->zlo;
        mg_vec3 q = mg_v3_add(mg_v3_add(w.origin, mg_v3_scale(w.u, x)), mg_v3_add(mg_v3_scale(w.v, y), mg_v3_scale(w.n, z)));
        st = push_event(l, q, o, n, lo, hi, err);
    }
    return st;
}

/* Heights (cut frame z) at which the unsafe region of cut ci of part k is sampled. */
static mg_status cut_heights(const mg_eval *a, size_t k, size_t ci, hlist *l, mg_error *err)
{
    const mg_eval_part *p = &a->parts[k];
    const mg_prism *pr = &p->cuts[ci];
    mg_frame w = world_frame(p, &pr->frame);
    /* from the floor to the top of the part along n (both in the part's frame) */
    double top, bottom;
    mg_stock_extent(&(p)->src->stock, &pr->frame, &top, &bottom);
    double lo = pr->zlo, hi = isfinite(pr->zhi) ? fmin(pr->zhi, top) : top;
    l->n = 0;
    if (!(hi > lo))
        return MG_OK;
    size_t nstep = (size_t)ceil((hi - lo) / FLIP_STEP);
    if (nstep < 1)
        nstep = 1;
    mg_status st = MG_OK;
    for (size_t s = 0; s < nstep && !st; s++)
        st = hpush(l, lo + ((double)s + 0.5) * (hi - lo) / (double)nstep, err);
    for (size_t m = 0; m < a->nparts && !st; m++) {
        const mg_eval_part *q = &a->parts[m];
        st = prism_events(q, &q->stock, w.origin, w.n, lo, hi, l, err);
        for (size_t c = 0; c < q->ncuts && !st; c++)
            st = prism_events(q, &q->cuts[c], w.origin, w.n, lo, hi, l, err);
    }
    if (st)
        return st;
    qsort(l->h, l->n, sizeof *l->h, mg_cmp_double);
    size_t o = 0;
    for (size_t i = 0; i < l->n; i++)
        if (o == 0 || l->h[i] - l->h[o - 1] > 1e-6)
            l->h[o++] = l->h[i];
    l->n = o;
    return MG_OK;
}

/* Unsafe region of cut ci of part k (cut frame coordinates), clipped to the box `clip`.
 * `design` (may be NULL): also forbid part k's design material. */
static mg_status unsafe_region(mg_eval *a, const mg_eval *design, size_t k, size_t ci, const mg_shape *clip,
                               double clear, mg_shape *out, mg_shape *foot, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (foot)
        memset(foot, 0, sizeof *foot);
    mg_eval_part *p = &a->parts[k];
    mg_prism *pr = &p->cuts[ci];
    hlist hl = {0};
    mg_status st = cut_heights(a, k, ci, &hl, err);
    mg_shape hidden = pr->shape; /* part k without cut i */
    pr->shape = (mg_shape){0};
    mg_frame w = world_frame(p, &pr->frame);
    for (size_t s = 0; s < hl.n && !st; s++) {
        mg_frame pl = w;
        pl.origin = mg_v3_add(w.origin, mg_v3_scale(w.n, hl.h[s]));
        mg_shape K = {0}, O = {0}, U = {0};
        st = mg_eval_part_section(&a->parts[k], &pl, FLIP_FLAT, &K, err);
        if (!st && K.n)
            st = mg_shape_boolean_into(&K, clip, MG_BOOL_INTERSECTION, err);
        if (!st && K.n && foot)
            st = mg_shape_boolean_into(foot, &K, MG_BOOL_UNION, err);
        for (size_t m = 0; m < a->nparts && !st && K.n; m++) {
            if (m == k)
                continue;
            mg_shape S = {0};
            st = mg_eval_part_section(&a->parts[m], &pl, FLIP_FLAT, &S, err);
            if (!st && S.n)
                st = mg_shape_boolean_into(&O, &S, MG_BOOL_UNION, err);
            mg_shape_free(&S);
        }
        if (!st && K.n && O.n && clear > 0.0 && !design) {
            /* a fit allowance: part k may also remove what lies within `clear` of the
             * others' material */
            mg_shape Od = {0};
            st = mg_shape_dilate(&O, clear, &Od, err);
            mg_shape_free(&O);
            O = Od;
        }
        if (!st && K.n && design) {
            /* others' material that k's design does not hold is all k may remove */
            mg_shape D = {0};
            st = mg_eval_part_section(&design->parts[k], &pl, FLIP_FLAT, &D, err);
            if (!st && D.n && O.n)
                st = mg_shape_boolean_into(&O, &D, MG_BOOL_DIFFERENCE, err);
            mg_shape_free(&D);
        }
        if (!st && K.n)
            st = mg_shape_boolean(&K, &O, MG_BOOL_DIFFERENCE, &U, err);
        if (!st && U.n)
            st = mg_shape_boolean_into(out, &U, MG_BOOL_UNION, err);
        mg_shape_free(&K);
        mg_shape_free(&O);
        mg_shape_free(&U);
    }
    pr->shape = hidden;
    free(hl.h);
    if (st) {
        mg_shape_free(out);
        if (foot)
            mg_shape_free(foot);
    }
    return st;
}

/* One update of cut ci of part k inside the window W; *grew: its area grew by more than
 * 1e-6 mm^2. */
static mg_status grow_cut(mg_eval *a, const mg_eval *design, const mg_shape *W, double r, size_t k, size_t ci,
                          bool own, double clear, bool *grew, double *gain, mg_error *err)
{
    *grew = false;
    if (gain)
        *gain = 0.0;
    if (W->n == 0)
        return MG_OK;
    mg_prism *pr = &a->parts[k].cuts[ci];
    mg_shape box = {0}, U = {0}, A = {0}, C = {0}, N = {0}, F = {0};
    mg_bbox2 b = mg_shape_bbox(W);
    mg_status st = mg_shape_rect(b.minx - 1.0, b.miny - 1.0, b.maxx + 1.0, b.maxy + 1.0, &box, err);
    if (!st)
        st = unsafe_region(a, own ? NULL : design, k, ci, &box, clear, &U, gain ? &F : NULL, err);
    if (!st)
        st = mg_shape_boolean(W, &U, MG_BOOL_DIFFERENCE, &A, err);
    if (!st && A.n)
        st = mg_shape_open(&A, r, &C, err);
    if (!st && C.n && gain) {
        /* the area of the part's footprint (over the heights) the new region covers */
        mg_shape G = {0};
        st = mg_shape_boolean(&C, &F, MG_BOOL_INTERSECTION, &G, err);
        *gain = G.n ? mg_shape_area(&G) : 0.0;
        mg_shape_free(&G);
    }
    if (!st && C.n)
        st = mg_shape_boolean(&pr->shape, &C, MG_BOOL_UNION, &N, err);
    if (!st && C.n) {
        double a0 = mg_shape_area(&pr->shape), a1 = mg_shape_area(&N);
        if (a1 > a0 + 1e-6) {
            mg_shape_free(&pr->shape);
            pr->shape = N;
            N = (mg_shape){0};
            pr->bbox = mg_shape_bbox(&pr->shape);
            *grew = true;
        }
    }
    mg_shape_free(&box);
    mg_shape_free(&U);
    mg_shape_free(&A);
    mg_shape_free(&C);
    mg_shape_free(&N);
    mg_shape_free(&F);
    return st;
}

/* A cut the stage works on: an original cut, or a new one on a mating part. */
typedef struct fcut {
    size_t part, idx;   /* a->parts[part].cuts[idx] */
    double r;
    mg_shape W;         /* window, cut frame */
    bool isnew;
    size_t from;        /* new cuts: the fcut whose residual it takes */
} fcut;

typedef struct flist {
    fcut *c;
    size_t n, cap;
} flist;

static mg_status fpush(flist *l, mg_error *err)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 16;
        fcut *nf = realloc(l->c, nc * sizeof *nf);
        if (!nf)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        l->c = nf;
        l->cap = nc;
    }
    memset(&l->c[l->n++], 0, sizeof *l->c);
    return MG_OK;
}

/* Gauss-Seidel passes over every cut; pass 0 of a run without own design allowed. */
static mg_status run_passes(mg_eval *a, const mg_eval *design, flist *L, int npass, bool first_restricted,
                            const mg_opt_options *o, opt_flip_report *rep, mg_error *err)
{
    mg_status st = MG_OK;
    for (int pass = 0; pass < npass && !st; pass++) {
        bool any = false, own = !(first_restricted && pass == 0);
        char stage[64];
        snprintf(stage, sizeof stage, "flip pass %d", rep->passes + 1);
        for (size_t i = 0; i < L->n && !st; i++) {
            if (o->progress)
                o->progress(o->progress_user, stage, (int)i, (int)L->n, 0.0);
            bool grew = false;
            st = grow_cut(a, design, &L->c[i].W, L->c[i].r, L->c[i].part, L->c[i].idx, own, o->clearance, &grew, NULL,
                          err);
            if (grew) {
                any = true;
                rep->grown++;
            }
        }
        rep->passes++;
        if (o->progress)
            o->progress(o->progress_user, stage, (int)L->n, (int)L->n, 0.0);
        if (!any && own)
            break;
    }
    return st;
}

/* Append an empty prism to part m of the evaluated joint. */
static mg_status add_prism(mg_eval_part *p, const mg_frame *frame, double depth, mg_error *err)
{
    mg_prism *np = realloc(p->cuts, (p->ncuts + 1) * sizeof *np);
    if (!np)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    p->cuts = np;
    mg_prism *pr = &p->cuts[p->ncuts++];
    memset(pr, 0, sizeof *pr);
    pr->frame = *frame;
    pr->zlo = -depth;
    pr->zhi = INFINITY;
    return MG_OK;
}

/* The best trial of a new cut on part m from one side of cut `src` (world frame wi,
 * depth range `depth`): the full depth first, then shallower ones (the plane stays, so
 * from the tool's side the floor rises and from the other side the top drops: a layer
 * next to the far end may block every disk). The trial that removes the most of the
 * part's footprint x depth wins; best->k < 0: none removes anything. */
typedef struct trial {
    int k;          /* index into frac[], -1: none */
    double score, depth;
    mg_frame frame; /* part-local */
    mg_shape W, C;  /* window and removed region, cut frame */
} trial;

static const double frac[] = {1.0, 0.9, 0.75, 0.5, 0.25};

static mg_status best_trial(mg_eval *a, const mg_eval *design, const fcut *src, const mg_frame *wi,
                            double depth, double rarea, const mg_shape *Wr, size_t m, int side, double clear,
                            trial *best, mg_error *err)
{
    memset(best, 0, sizeof *best);
    best->k = -1;
    best->score = 1e-4;
    mg_eval_part *pm = &a->parts[m];
    mg_vec3 org = side ? mg_v3_add(wi->origin, mg_v3_scale(wi->n, -depth)) : wi->origin;
    mg_vec3 nw = side ? mg_v3_scale(wi->n, -1.0) : wi->n;
    mg_frame fl;
    mg_status st = mg_frame_from_normal(mg_xform_apply(&pm->inv, org), mg_xform_rotate(&pm->inv, nw), &fl, err);
    if (st)
        return st;
    mg_frame fw = world_frame(pm, &fl);
    double A[2][2];
    mg_vec2 t;
    opt_frame_map(wi, &fw, A, &t);
    for (int q = 0; q < 5 && !st; q++) {
        double d = depth * frac[q];
        mg_shape W = {0};
        st = opt_shape_xform(Wr, A, t, &W, err);
        if (!st)
            st = add_prism(pm, &fl, d, err);
        if (st) {
            mg_shape_free(&W);
            break;
        }
        bool grew = false;
        double gain = 0.0;
        st = grow_cut(a, design, &W, src->r, m, pm->ncuts - 1, true, clear, &grew, &gain, err);
        mg_prism *tp = &pm->cuts[--pm->ncuts]; /* the trial prism comes off again */
        if (!st && grew && gain * d > best->score) {
            mg_shape_free(&best->W);
            mg_shape_free(&best->C);
            *best = (trial){q, gain * d, d, fl, W, tp->shape};
            W = (mg_shape){0};
            tp->shape = (mg_shape){0};
        }
        mg_shape_free(&tp->shape);
        mg_shape_free(&W);
        if (best->k == 0 && gain >= 0.5 * rarea)
            break; /* the full range takes most of the residual */
    }
    return st;
}

/* Make a winning trial a cut of part m (it takes the trial's shapes). */
static mg_status keep_trial(mg_eval *a, flist *L, size_t from, size_t m, double r, trial *tr, mg_error *err)
{
    mg_eval_part *pm = &a->parts[m];
    mg_status st = add_prism(pm, &tr->frame, tr->depth, err);
    if (!st) {
        mg_prism *pr = &pm->cuts[pm->ncuts - 1];
        pr->shape = tr->C;
        tr->C = (mg_shape){0};
        pr->bbox = mg_shape_bbox(&pr->shape);
        st = fpush(L, err);
    }
    if (!st) {
        fcut *c = &L->c[L->n - 1];
        c->part = m;
        c->idx = pm->ncuts - 1;
        c->r = r;
        c->W = tr->W;
        tr->W = (mg_shape){0};
        c->isnew = true;
        c->from = from;
    }
    return st;
}

/* New cuts: where the residual f_i - C_i of cut i still lies in another part m, try a
 * cut on m along the same direction, from the tool's side (same plane) and from the
 * opposite side (plane at the floor), windowed to dilate(residual, 2r) (best_trial).
 * Kept only when it removes something (every rule of grow_cut holds for it). */
static mg_status new_cuts(mg_eval *a, const mg_eval *design, flist *L, size_t norig, const mg_opt_options *o,
                          opt_flip_report *rep, mg_error *err)
{
    mg_status st = MG_OK;
    for (size_t i = 0; i < norig && !st; i++) {
        if (o->progress)
            o->progress(o->progress_user, "flip new cuts", (int)i, (int)norig, 0.0);
        fcut src = L->c[i];
        mg_eval_part *pk = &a->parts[src.part];
        const mg_prism *pi = &pk->cuts[src.idx];
        mg_shape R = {0}, Wr = {0};
        st = mg_shape_boolean(&design->parts[src.part].cuts[src.idx].shape, &pi->shape, MG_BOOL_DIFFERENCE, &R, err);
        double rarea = R.n ? mg_shape_area(&R) : 0.0;
        if (!st && rarea > 1e-4)
            st = mg_shape_dilate(&R, 2.0 * src.r, &Wr, err);
        mg_frame wi = world_frame(pk, &pi->frame);
        double depth = -pi->zlo;
        for (size_t m = 0; m < a->nparts && !st && Wr.n; m++)
            for (int side = 0; side < 2 && !st && m != src.part; side++) {
                trial tr;
                st = best_trial(a, design, &src, &wi, depth, rarea, &Wr, m, side, o->clearance, &tr, err);
                if (!st && tr.k >= 0) {
                    st = keep_trial(a, L, i, m, src.r, &tr, err);
                    rep->new_cuts += st == MG_OK;
                }
                mg_shape_free(&tr.W);
                mg_shape_free(&tr.C);
            }
        mg_shape_free(&R);
        mg_shape_free(&Wr);
    }
    return st;
}

/* The profile a cut is written with: dilate(polyarc(erode(C)), r) = C (C is r-open). */
static mg_status final_profile(const mg_shape *C, double r, mg_csg **out, mg_error *err)
{
    *out = NULL;
    mg_shape path = {0};
    mg_status st = mg_shape_erode(C, r, &path, err);
    if (!st && path.n) {
        *out = opt_dilated_profile(&path, r);
        if (!*out)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    mg_shape_free(&path);
    return st;
}

static mg_status append_new_cut(const mg_joint *j, const mg_eval *a, mg_joint *out, const fcut *c,
                                const fcut *from, mg_csg *prof, mg_error *err)
{
    mg_part *p = &out->parts[c->part];
    const mg_part *sp = &j->parts[from->part];
    const char *sname = sp->cuts[from->idx].name ? sp->cuts[from->idx].name : "cut";
    char base[160], name[192];
    snprintf(base, sizeof base, "%s_%s_fit", sp->name ? sp->name : "part", sname);
    mg_part_unique_cut_name(p, base, name, sizeof name);
    const mg_prism *pr = &a->parts[c->part].cuts[c->idx];
    double radius = fabs(c->r - out->tool_radius) <= 1e-12 ? NAN : c->r;
    return mg_part_add_cut(p, &pr->frame, -pr->zlo, radius, name, prof, err);
}

mg_status opt_flip(const mg_joint *j, double r, const mg_opt_options *o, mg_joint *out, opt_flip_report *rep, mg_error *err)
{
    bool allow_new = !o->no_new_cuts;
    memset(rep, 0, sizeof *rep);
    mg_eval *a = NULL, *design = NULL;
    flist L = {0};
    mg_status st = mg_eval_new(j, r, MG_CUTS_OPENED, 0.0, &a, err); /* cuts = open(f_i, r_i): MO */
    if (!st)
        st = mg_eval_new(j, 0.0, MG_CUTS_DESIGN, 0.0, &design, err);
    for (size_t k = 0; k < j->nparts && !st; k++)
        for (size_t c = 0; c < j->parts[k].ncuts && !st; c++) {
            double rc = mg_cut_radius(j, &j->parts[k].cuts[c], r);
            const mg_shape *f = &design->parts[k].cuts[c].shape;
            if (!(rc > 0.0) || f->n == 0)
                continue;
            st = fpush(&L, err);
            if (st)
                break;
            fcut *fc = &L.c[L.n - 1];
            fc->part = k;
            fc->idx = c;
            fc->r = rc;
            st = mg_shape_dilate(f, 2.0 * rc, &fc->W, err);
        }
    size_t norig = L.n;
    if (!st)
        st = run_passes(a, design, &L, FLIP_PASSES, true, o, rep, err);
    if (!st && allow_new) {
        st = new_cuts(a, design, &L, norig, o, rep, err);
        if (!st && L.n > norig)
            st = run_passes(a, design, &L, 2, false, o, rep, err);
    }
    /* write every cut back as dilate(erode(C), r) (or open(profile, r) when nothing is
     * millable: it removes nothing), then the new cuts */
    for (size_t i = 0; i < L.n && !st; i++) {
        const fcut *c = &L.c[i];
        mg_csg *prof = NULL;
        st = final_profile(&a->parts[c->part].cuts[c->idx].shape, c->r, &prof, err);
        if (st)
            break;
        if (c->isnew) {
            if (prof)
                st = append_new_cut(j, a, out, c, &L.c[c->from], prof, err);
            continue;
        }
        mg_cut *cut = &out->parts[c->part].cuts[c->idx];
        if (prof) {
            mg_csg_free(cut->profile);
            cut->profile = prof;
        } else {
            st = mg_cut_wrap_open(cut, c->r, err);
        }
    }
    for (size_t i = 0; i < L.n; i++)
        mg_shape_free(&L.c[i].W);
    free(L.c);
    mg_eval_free(a);
    mg_eval_free(design);
    return st;
}
