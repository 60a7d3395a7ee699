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
static mg_status push_event(hlist *l, mg_vec3 q, mg_vec3 o, mg_vec3 n, double lo, double hi, double off,
                            mg_error *err)
{
    double h = mg_v3_dot(mg_v3_sub(q, o), n);
    for (int s = off > 0.0 ? -1 : 1; s <= 1; s += 2)
        if (h + s * off > lo && h + s * off < hi) {
            mg_status st = hpush(l, h + s * off, err);
            if (st)
                return st;
        }
    return MG_OK;
}

/* Projections onto the line (o, n) of the corners of a prism's 3D box (z clipped to the
 * part's box): the heights where the prism can start or stop meeting a plane. A prism
 * parallel to n has only its floor and top as events. */
static mg_status prism_events(const mg_eval_part *p, const mg_prism *pr, mg_vec3 o, mg_vec3 n, double lo, double hi,
                              double off, hlist *l, mg_error *err)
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
        st = push_event(l, q, o, n, lo, hi, off, err);
    }
    return st;
}

/* Append the event heights along (o, n) of every stock and cut of the joint inside
 * (lo, hi) (each offset by +-off, or exact when off = 0), then sort l and merge heights
 * closer than `merge`. */
static mg_status all_events(const mg_eval *a, mg_vec3 o, mg_vec3 n, double lo, double hi, double off, double merge,
                            hlist *l, mg_error *err)
{
    mg_status st = MG_OK;
    for (size_t m = 0; m < a->nparts && !st; m++) {
        const mg_eval_part *q = &a->parts[m];
        st = prism_events(q, &q->stock, o, n, lo, hi, off, l, err);
        for (size_t c = 0; c < q->ncuts && !st; c++)
            st = prism_events(q, &q->cuts[c], o, n, lo, hi, off, l, err);
    }
    if (st)
        return st;
    if (l->n > 1) /* l->h may still be NULL */
        qsort(l->h, l->n, sizeof *l->h, mg_cmp_double);
    size_t k = 0;
    for (size_t i = 0; i < l->n; i++)
        if (k == 0 || l->h[i] - l->h[k - 1] > merge)
            l->h[k++] = l->h[i];
    l->n = k;
    return MG_OK;
}

/* Heights (cut frame z) at which the unsafe region of cut ci of part k is sampled. */
static mg_status cut_heights(const mg_eval *a, size_t k, size_t ci, bool floor, hlist *l, mg_error *err)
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
    /* `floor` (a trial of a new setup, whose window takes its band of overlap): a trial
     * prism has no shape yet, so its floor is no event of all_events; sample just above
     * it, else a wall slanted along n between the floor and the sample above opens a gap
     * (the finger joint's pin: its new -X cut, 1.75 deep, cut 1.9 mm^3 of the pin's
     * rounded edges between x = 5.53 and its floor at 5.75) */
    if (!st && floor && pr->shape.n == 0 && lo + FLIP_EVENT < hi)
        st = hpush(l, lo + FLIP_EVENT, err);
    if (!st)
        st = all_events(a, w.origin, w.n, lo, hi, FLIP_EVENT, 1e-6, l, err);
    return st;
}

/* What a growth may remove beyond the zero-gap rule: `clear` > 0, what lies within it of
 * the others' material (a fit allowance). The relief of overlap that remains is not a
 * growth rule but relief_disks below. */
typedef struct grow_rule {
    double clear;
    mg_memo *memo; /* of the sections (set on the evals) and the layers; may be NULL */
    bool extend;   /* trials of a new setup: the window takes its band of overlap (window_extend) */
} grow_rule;

/* The sampled heights of a cut with, at each, what only part k holds (U) and what it
 * shares with the others (I), both clipped and in the cut frame (part k without the cut). */
typedef struct layer {
    double h;
    mg_shape U, I;
} layer;

typedef struct layers {
    layer *v;
    size_t n;
    double lo, hi; /* the heights' range */
} layers;

static void layers_free(layers *l)
{
    for (size_t i = 0; i < l->n; i++) {
        mg_shape_free(&l->v[i].U);
        mg_shape_free(&l->v[i].I);
    }
    free(l->v);
    memset(l, 0, sizeof *l);
}

/* One height of an unsafe region: in the plane pl, K = part k's section clipped to
 * `clip`, I = K n (the others' sections) when want_I, U = what only part k holds (see
 * unsafe_region). */
static mg_status layer_eval(const mg_eval *a, const mg_eval *design, bool forbid_own, size_t k, const mg_shape *clip,
                            const grow_rule *rule, bool want_I, const mg_frame *pl, mg_shape *K, mg_shape *I,
                            mg_shape *U, mg_error *err)
{
    mg_shape O = {0};
    mg_status st = mg_eval_part_section(&a->parts[k], pl, FLIP_FLAT, K, err);
    if (!st && K->n)
        st = mg_shape_boolean_into(K, clip, MG_BOOL_INTERSECTION, err);
    for (size_t m = 0; m < a->nparts && !st && K->n; m++) {
        if (m == k)
            continue;
        mg_shape S = {0};
        st = mg_eval_part_section(&a->parts[m], pl, FLIP_FLAT, &S, err);
        if (!st && S.n)
            st = mg_shape_boolean_into(&O, &S, MG_BOOL_UNION, err);
        mg_shape_free(&S);
    }
    if (!st && K->n && O.n && want_I)
        st = mg_shape_boolean(K, &O, MG_BOOL_INTERSECTION, I, err);
    if (!st && K->n && O.n && rule->clear > 0.0 && !forbid_own) {
        /* a fit allowance: part k may also remove what lies within `clear` of the
         * others' material */
        mg_shape Od = {0};
        st = mg_shape_dilate(&O, rule->clear, &Od, err);
        mg_shape_free(&O);
        O = Od;
    }
    if (!st && K->n && forbid_own) {
        /* others' material that k's design does not hold is all k may remove */
        mg_shape D = {0};
        st = mg_eval_part_section(&design->parts[k], pl, FLIP_FLAT, &D, err);
        if (!st && D.n && O.n)
            st = mg_shape_boolean_into(&O, &D, MG_BOOL_DIFFERENCE, err);
        mg_shape_free(&D);
    }
    if (!st && K->n)
        st = mg_shape_boolean(K, &O, MG_BOOL_DIFFERENCE, U, err);
    mg_shape_free(&O);
    return st;
}

/* The digest of everything layer_eval depends on but the plane. */
static mg_digest layer_key(const mg_eval *a, const mg_eval *design, bool forbid_own, size_t k, const mg_shape *clip,
                            const grow_rule *rule, bool want_I)
{
    mg_digest d = mg_digest_start(2);
    mg_digest_word(&d, k);
    mg_digest_word(&d, (uint64_t)forbid_own << 1 | (uint64_t)want_I);
    mg_digest_double(&d, rule->clear);
    mg_digest_shape(&d, clip);
    for (size_t m = 0; m < a->nparts; m++)
        mg_digest_part(&d, &a->parts[m]);
    if (forbid_own)
        mg_digest_part(&d, &design->parts[k]);
    return d;
}

/* The key of the layer in plane pl: when every section layer_eval takes there is fixed
 * by prisms parallel to the plane (mg_eval_part_section_inputs), those inputs, else the
 * plane. The heights between two events of an axis-parallel joint then share one entry,
 * across the trial depths of a new cut too (each samples its own heights). */
static mg_digest layer_plane_key(const mg_eval *a, const mg_eval *design, bool forbid_own, size_t k, mg_digest base,
                                 const mg_frame *pl)
{
    mg_digest key = base;
    mg_digest_word(&key, 1);
    bool fixed = true;
    for (size_t m = 0; m < a->nparts && fixed; m++)
        fixed = mg_eval_part_section_inputs(&a->parts[m], pl, &key);
    if (fixed && forbid_own)
        fixed = mg_eval_part_section_inputs(&design->parts[k], pl, &key);
    if (fixed)
        return key;
    key = base;
    mg_digest_word(&key, 0);
    mg_digest_frame(&key, pl);
    return key;
}

/* layer_eval through the memo (rule->memo): the same parts, clip and sections give the
 * same three shapes. */
static mg_status layer_memo(const mg_eval *a, const mg_eval *design, bool forbid_own, size_t k, const mg_shape *clip,
                            const grow_rule *rule, bool want_I, mg_digest base, const mg_frame *pl, mg_shape *K,
                            mg_shape *I, mg_shape *U, mg_error *err)
{
    mg_digest key = layer_plane_key(a, design, forbid_own, k, base, pl);
    mg_shape v[MG_MEMO_SHAPES];
    mg_status st;
    if (mg_memo_get(rule->memo, key, v, &st, err)) {
        *K = v[0];
        *I = v[1];
        *U = v[2];
        return st;
    }
    st = layer_eval(a, design, forbid_own, k, clip, rule, want_I, pl, K, I, U, err);
    if (!st) {
        v[0] = *K;
        v[1] = *I;
        v[2] = *U;
        mg_memo_put(rule->memo, key, v);
    }
    return st;
}

/* Unsafe region of cut ci of part k (cut frame coordinates), clipped to the box `clip`.
 * `design` (may be NULL): also forbid part k's design material. */
static mg_status unsafe_region(mg_eval *a, const mg_eval *design, bool forbid_own, size_t k, size_t ci,
                               const mg_shape *clip, const grow_rule *rule, mg_shape *out, mg_shape *foot,
                               mg_shape *ovl, layers *lay, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (foot)
        memset(foot, 0, sizeof *foot);
    if (ovl)
        memset(ovl, 0, sizeof *ovl);
    mg_eval_part *p = &a->parts[k];
    mg_prism *pr = &p->cuts[ci];
    hlist hl = {0};
    mg_status st = cut_heights(a, k, ci, rule->extend && !(rule->clear > 0.0), &hl, err);
    if (!st && lay && hl.n) {
        lay->v = calloc(hl.n, sizeof *lay->v);
        if (!lay->v)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        double top, bottom;
        mg_stock_extent(&p->src->stock, &pr->frame, &top, &bottom);
        lay->lo = pr->zlo;
        lay->hi = isfinite(pr->zhi) ? fmin(pr->zhi, top) : top;
    }
    mg_shape hidden = pr->shape; /* part k without cut i */
    pr->shape = (mg_shape){0};
    mg_frame w = world_frame(p, &pr->frame);
    mg_digest base = layer_key(a, design, forbid_own, k, clip, rule, ovl != NULL);
    for (size_t s = 0; s < hl.n && !st; s++) {
        mg_frame pl = w;
        pl.origin = mg_v3_add(w.origin, mg_v3_scale(w.n, hl.h[s]));
        mg_shape K = {0}, I = {0}, U = {0};
        st = layer_memo(a, design, forbid_own, k, clip, rule, ovl != NULL, base, &pl, &K, &I, &U, err);
        if (!st && K.n && foot)
            st = mg_shape_boolean_into(foot, &K, MG_BOOL_UNION, err);
        if (!st && I.n && ovl)
            st = mg_shape_boolean_into(ovl, &I, MG_BOOL_UNION, err);
        if (!st && lay && lay->v) {
            layer *ly = &lay->v[lay->n++];
            ly->h = hl.h[s];
            ly->I = I;
            I = (mg_shape){0};
            if (U.n)
                st = mg_shape_copy(&ly->U, &U, err);
        }
        if (!st && U.n)
            st = mg_shape_boolean_into(out, &U, MG_BOOL_UNION, err);
        mg_shape_free(&K);
        mg_shape_free(&I);
        mg_shape_free(&U);
    }
    pr->shape = hidden;
    free(hl.h);
    if (st) {
        mg_shape_free(out);
        if (foot)
            mg_shape_free(foot);
        if (ovl)
            mg_shape_free(ovl);
        if (lay)
            layers_free(lay);
    }
    return st;
}

/* A new cut's window W grown by the overlap its part k holds along the cut (ovl: the
 * union over the cut's heights of k's material another part also holds): each piece of
 * dilate(ovl, 2r) that meets W joins it. A new cut then takes a whole band of overlap it
 * reaches, not only the part within 2r of the residual it was made for; else a second
 * new cut from the other end takes the rest and the corner between the two stays, which
 * neither bit reaches (the finger joint: board_b's new -X cut took its slot fillets in
 * board_a's fingers down to y = 7.33 only, board_a's new -Y cut stopped there, and 20.7
 * mm^3 stayed). The zero-gap rule still decides what the cut removes. */
static mg_status window_extend(const mg_shape *ovl, double r, mg_shape *W, mg_error *err)
{
    if (ovl->n == 0 || W->n == 0)
        return MG_OK;
    mg_shape D = {0}, F = {0};
    mg_status st = mg_shape_dilate(ovl, 2.0 * r, &D, err);
    for (size_t l = 0; l < D.n && !st; l++) {
        if (mg_loop_signed_area(&D.loops[l]) <= 0.0)
            continue; /* a hole: its outer loop decides */
        mg_shape S = {0}, T = {0};
        st = mg_shape_from_loops(&D.loops[l], 1, &S, err);
        if (!st)
            st = mg_shape_boolean(&S, W, MG_BOOL_INTERSECTION, &T, err);
        if (!st && T.n && mg_shape_area(&T) > 1e-6)
            st = mg_shape_boolean_into(&F, &S, MG_BOOL_UNION, err);
        mg_shape_free(&S);
        mg_shape_free(&T);
    }
    if (!st && F.n)
        st = mg_shape_boolean_into(&F, &D, MG_BOOL_INTERSECTION, err);
    if (!st && F.n)
        st = mg_shape_boolean_into(W, &F, MG_BOOL_UNION, err);
    mg_shape_free(&D);
    mg_shape_free(&F);
    return st;
}

/* One update of cut ci of part k inside the window W; *grew: its area grew by more than
 * 1e-6 mm^2. With `gain` (a trial of a new cut), *gain gets the area of the part's
 * footprint the new region covers; when the trial is a new setup's (rule->extend), W is
 * first grown by the overlap along the cut (window_extend; the trial keeps it), with a
 * clearance too (the finger joint's pin lost its whole section that way until the
 * kernel's inner-join fault was fixed, docs/benchmarks.md, "Fifth session: lead").
 * Trials along existing setups keep their windows (extended too, daimochi-tsugi with
 * two bits kept 21 mm^3). */
static mg_status grow_cut(mg_eval *a, const mg_eval *design, mg_shape *W, double r, size_t k, size_t ci,
                          bool own, const grow_rule *rule, bool *grew, double *gain, mg_error *err)
{
    *grew = false;
    if (gain)
        *gain = 0.0;
    if (W->n == 0)
        return MG_OK;
    mg_prism *pr = &a->parts[k].cuts[ci];
    mg_shape box = {0}, U = {0}, A = {0}, C = {0}, N = {0}, F = {0}, P = {0};
    mg_bbox2 b = mg_shape_bbox(W);
    mg_status st = MG_OK;
    bool extend = gain && rule->extend;
    if (extend) { /* the clip holds the part's whole stock seen along the cut */
        mg_shape S = {0};
        double zt, zb;
        st = mg_eval_stock_projection(&a->parts[k], &pr->frame, &S, &zt, &zb, err);
        mg_bbox2 sb = S.n ? mg_shape_bbox(&S) : b;
        b = (mg_bbox2){fmin(b.minx, sb.minx - 2.0 * r), fmin(b.miny, sb.miny - 2.0 * r),
                       fmax(b.maxx, sb.maxx + 2.0 * r), fmax(b.maxy, sb.maxy + 2.0 * r)};
        mg_shape_free(&S);
    }
    if (!st)
        st = mg_shape_rect(b.minx - 1.0, b.miny - 1.0, b.maxx + 1.0, b.maxy + 1.0, &box, err);
    if (!st)
        st = unsafe_region(a, design, !own, k, ci, &box, rule, &U, gain ? &F : NULL, extend ? &P : NULL, NULL, err);
    if (!st && extend)
        st = window_extend(&P, r, W, err);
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
    mg_shape_free(&P);
    return st;
}

/* A cut the stage works on: an original cut, or a new one on a mating part. */
typedef struct fcut {
    size_t part, idx;   /* a->parts[part].cuts[idx] */
    double r;
    mg_shape W;         /* window, cut frame */
    bool isnew;
    bool disk;          /* a relief disk's prism: its window is its shape, it never grows */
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

/* Gauss-Seidel passes over every cut; pass 0 of a run without own design allowed.
 * *settled (may be NULL): the last pass grew no cut (the state is a fixed point of the
 * zero-gap rule). changed (may be NULL: every cut runs): one flag per part; only the
 * cuts of a part flagged run, and a cut that grows flags its part. For a state that was
 * settled and has since only lost material from the flagged parts, that is the same
 * pass: a cut's unsafe region U = union_h (K_h - O_h) keeps its K_h when its part is
 * unchanged, while the others' sections O_h only shrink (and new prisms only add
 * heights), so U only grows and open(W - U) only shrinks: it grew nothing before, it
 * grows nothing now. */
static mg_status run_passes(mg_eval *a, const mg_eval *design, flist *L, int npass, bool first_restricted,
                            const grow_rule *rule, const mg_opt_options *o, opt_flip_report *rep, bool *changed,
                            bool *settled, mg_error *err)
{
    mg_status st = MG_OK;
    bool any = true, own = true;
    for (int pass = 0; pass < npass && !st; pass++) {
        own = !(first_restricted && pass == 0);
        any = false;
        char stage[64];
        snprintf(stage, sizeof stage, "flip pass %d", rep->passes + 1);
        for (size_t i = 0; i < L->n && !st; i++) {
            if (o->progress)
                o->progress(o->progress_user, stage, (int)i, (int)L->n, 0.0);
            if (L->c[i].disk)
                continue; /* open(W - U) lies in W = its shape */
            if (changed && !changed[L->c[i].part])
                continue; /* nothing it could take has appeared (see above) */
            bool grew = false;
            st = grow_cut(a, design, &L->c[i].W, L->c[i].r, L->c[i].part, L->c[i].idx, own, rule, &grew, NULL,
                          err);
            if (grew) {
                any = true;
                rep->grown++;
                if (changed)
                    changed[L->c[i].part] = true;
            }
        }
        rep->passes++;
        if (o->progress)
            o->progress(o->progress_user, stage, (int)L->n, (int)L->n, 0.0);
        if (!any && own)
            break;
    }
    if (settled)
        *settled = !st && !any && own;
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
 * next to the far end may block every disk): fractions of the range and every height
 * in it where a stock face or cut floor lies (the floor must stop exactly where the
 * other part's material ends: the unsafe region is a union over heights, so a floor
 * just past a face forbids every column of the face). The trial that removes the most
 * of the part's footprint x depth wins; best->k < 0: none removes anything. */
typedef struct trial {
    int k;          /* index of the winning depth, -1: none */
    double score, depth;
    double gain;    /* footprint area the winner removes (mm^2) */
    mg_frame frame; /* part-local */
    mg_shape W, C;  /* window and removed region, cut frame */
} trial;

static const double frac[] = {1.0, 0.9, 0.75, 0.5, 0.25};
#define FLIP_MAX_DEPTHS 24 /* trial depths per side, fractions included */

/* Trial depths for one side: fractions of `depth`, then the event heights h in
 * (-depth, 0) of the source frame (side 0: floor at h, d = -h; side 1: top at h,
 * d = h + depth). */
static mg_status trial_depths(const mg_eval *a, const mg_frame *wi, double depth, int side, double *d, int *nd,
                              mg_error *err)
{
    *nd = 0;
    for (size_t q = 0; q < sizeof frac / sizeof frac[0]; q++)
        d[(*nd)++] = depth * frac[q];
    hlist hl = {0};
    mg_status st = all_events(a, wi->origin, wi->n, -depth + 1e-3, -1e-3, 0.0, 0.05, &hl, err);
    for (size_t i = 0; i < hl.n && !st && *nd < FLIP_MAX_DEPTHS; i++) {
        double v = side ? hl.h[i] + depth : -hl.h[i];
        bool dup = false;
        for (int q = 0; q < *nd; q++)
            dup = dup || fabs(d[q] - v) < 0.05;
        if (!dup)
            d[(*nd)++] = v;
    }
    free(hl.h);
    return st;
}

/* The best of the trial depths dl[0..nd) of a new prism on part m with the part-local
 * frame fl and the window W (fl's coordinates); rarea: the residual's area (the full
 * depth, dl[0], stops the search when it takes half of it). */
static mg_status trial_frame(mg_eval *a, const mg_eval *design, double r, const mg_frame *fl, const mg_shape *W,
                             const double *dl, int nd, double rarea, size_t m, const grow_rule *rule, trial *best,
                             mg_error *err)
{
    memset(best, 0, sizeof *best);
    best->k = -1;
    best->score = 1e-4;
    mg_eval_part *pm = &a->parts[m];
    mg_status st = MG_OK;
    for (int q = 0; q < nd && !st; q++) {
        double d = dl[q];
        if (!(d > 0.0))
            continue;
        mg_shape Wq = {0};
        st = mg_shape_copy(&Wq, W, err);
        if (!st)
            st = add_prism(pm, fl, d, err);
        if (st) {
            mg_shape_free(&Wq);
            break;
        }
        bool grew = false;
        double gain = 0.0;
        st = grow_cut(a, design, &Wq, r, m, pm->ncuts - 1, true, rule, &grew, &gain, err);
        mg_prism *tp = &pm->cuts[--pm->ncuts]; /* the trial prism comes off again */
        if (!st && grew && gain * d > best->score) {
            mg_shape_free(&best->W);
            mg_shape_free(&best->C);
            *best = (trial){q, gain * d, d, gain, *fl, Wq, tp->shape};
            Wq = (mg_shape){0};
            tp->shape = (mg_shape){0};
        }
        mg_shape_free(&tp->shape);
        mg_shape_free(&Wq);
        if (best->k == 0 && gain >= 0.5 * rarea)
            break; /* the full range takes most of the residual */
    }
    return st;
}

static mg_status best_trial(mg_eval *a, const mg_eval *design, const fcut *src, const mg_frame *wi,
                            double depth, double rarea, const mg_shape *Wr, size_t m, int side,
                            const grow_rule *rule, trial *best, mg_error *err)
{
    memset(best, 0, sizeof *best);
    best->k = -1;
    mg_eval_part *pm = &a->parts[m];
    mg_vec3 org = side ? mg_v3_add(wi->origin, mg_v3_scale(wi->n, -depth)) : wi->origin;
    mg_vec3 nw = side ? mg_v3_scale(wi->n, -1.0) : wi->n;
    mg_frame fl;
    mg_status st = mg_frame_from_normal(mg_xform_apply(&pm->inv, org), mg_xform_rotate(&pm->inv, nw), &fl, err);
    double dl[FLIP_MAX_DEPTHS];
    int nd = 0;
    if (!st)
        st = trial_depths(a, wi, depth, side, dl, &nd, err);
    if (st)
        return st;
    mg_frame fw = world_frame(pm, &fl);
    double A[2][2];
    mg_vec2 t;
    opt_frame_map(wi, &fw, A, &t);
    mg_shape W = {0};
    st = opt_shape_xform(Wr, A, t, &W, err);
    if (!st)
        st = trial_frame(a, design, src->r, &fl, &W, dl, nd, rarea, m, rule, best, err);
    mg_shape_free(&W);
    return st;
}

/* Make a winning trial a cut of part m (it takes the trial's shapes). */
static mg_status keep_trial(mg_eval *a, flist *L, size_t from, size_t m, double r, trial *tr, mg_error *err)
{
    mg_eval_part *pm = &a->parts[m];
    /* the plane goes onto the stock face the bit enters from (same prism: the origin
     * moves along n by the stock's top, the depth with it) */
    double top, bot;
    mg_stock_extent(&pm->src->stock, &tr->frame, &top, &bot);
    tr->frame.origin = mg_v3_add(tr->frame.origin, mg_v3_scale(tr->frame.n, top));
    tr->depth += top;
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

/* ---- setups: the directions a part is milled from ---- */

static bool same_dir(mg_vec3 a, mg_vec3 b) { return mg_v3_dot(a, b) > 1.0 - 1e-6; }

static mg_vec3 unit(mg_vec3 a)
{
    double l = sqrt(mg_v3_dot(a, a));
    return l > 0.0 ? mg_v3_scale(a, 1.0 / l) : a;
}

/* part p (evaluated) has a cut along the part-frame direction n */
static bool has_setup(const mg_eval_part *p, mg_vec3 n)
{
    for (size_t c = 0; c < p->ncuts; c++)
        if (same_dir(unit(p->cuts[c].frame.n), n))
            return true;
    return false;
}

static size_t setups_of(const mg_eval_part *p)
{
    size_t n = 0;
    for (size_t c = 0; c < p->ncuts; c++) {
        bool seen = false;
        for (size_t q = 0; q < c && !seen; q++)
            seen = same_dir(unit(p->cuts[q].frame.n), unit(p->cuts[c].frame.n));
        n += !seen;
    }
    return n;
}

/* a new setup along n (part frame) obeys the user's rules */
static bool new_setup_allowed(const mg_opt_options *o, const mg_eval_part *p, mg_vec3 n)
{
    /* the user allows end grain on the command line, or the joint file on this part */
    if (!o->allow_end_grain && !p->src->allow_end_grain && mg_stock_end_grain(&p->src->stock, n))
        return false;
    if (o->max_setups > 0 && setups_of(p) >= (size_t)o->max_setups)
        return false;
    if (o->ndirections == 0)
        return true;
    for (size_t i = 0; i < o->ndirections; i++)
        if (same_dir(unit(o->directions[i]), n))
            return true;
    return false;
}

#define FLIP_DIR_DEPTHS 10 /* trial depths of a cut along another direction */

/* A new cut on part m along another direction d (unit, part frame) than its source's:
 * the plane on m's stock face along d; the window is the residual's 3D box (its 2D box
 * rb over the source's heights [-depth, 0]) seen along d, grown by 2r; the depths: the
 * stock's whole extent along d, down to the box's bottom, and the event heights
 * between (trial_frame). */
static mg_status dir_trial(mg_eval *a, const mg_eval *design, const fcut *src, const mg_frame *wi, double depth,
                           const mg_bbox2 *rb, double rarea, size_t m, mg_vec3 d, const grow_rule *rule, trial *best,
                           mg_error *err)
{
    memset(best, 0, sizeof *best);
    best->k = -1;
    mg_eval_part *pm = &a->parts[m];
    mg_vec3 c = mg_v3_scale(mg_v3_add(pm->lo, pm->hi), 0.5);
    mg_frame fl;
    mg_status st = mg_frame_from_normal(c, d, &fl, err);
    if (st)
        return st;
    double top, bot;
    mg_stock_extent(&pm->src->stock, &fl, &top, &bot);
    fl.origin = mg_v3_add(c, mg_v3_scale(fl.n, top));
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY, zmin = INFINITY;
    for (int k = 0; k < 8; k++) {
        double x = k & 1 ? rb->maxx : rb->minx, y = k & 2 ? rb->maxy : rb->miny, z = k & 4 ? 0.0 : -depth;
        mg_vec3 w = mg_v3_add(mg_v3_add(wi->origin, mg_v3_scale(wi->u, x)), mg_v3_add(mg_v3_scale(wi->v, y), mg_v3_scale(wi->n, z)));
        mg_vec3 q = mg_frame_to_local(&fl, mg_xform_apply(&pm->inv, w));
        x0 = fmin(x0, q.x);
        y0 = fmin(y0, q.y);
        x1 = fmax(x1, q.x);
        y1 = fmax(y1, q.y);
        zmin = fmin(zmin, q.z);
    }
    double full = top - bot, dl[FLIP_DIR_DEPTHS];
    int nd = 0;
    dl[nd++] = full;
    if (-zmin > 0.0 && -zmin < full)
        dl[nd++] = -zmin;
    hlist hl = {0};
    mg_frame fw = world_frame(pm, &fl);
    st = all_events(a, fw.origin, fw.n, fmax(zmin, -full) + 1e-3, -1e-3, 0.0, 0.05, &hl, err);
    for (size_t i = hl.n; i-- > 0 && !st && nd < FLIP_DIR_DEPTHS;) /* deepest first */
        dl[nd++] = -hl.h[i];
    free(hl.h);
    mg_shape W = {0};
    if (!st)
        st = mg_shape_rect(x0 - 2.0 * src->r, y0 - 2.0 * src->r, x1 + 2.0 * src->r, y1 + 2.0 * src->r, &W, err);
    if (!st)
        st = trial_frame(a, design, src->r, &fl, &W, dl, nd, rarea, m, rule, best, err);
    mg_shape_free(&W);
    return st;
}

/* When no cut along the source's direction takes a residual from part m: the other
 * directions, the part's existing setups first (its cut normals and the axes it is
 * milled along), then, as a new setup within the rules, the six axes (a new setup only
 * when it takes at least half of the residual's area); the best trial of the first
 * group that has one is kept. */
static mg_status other_dirs(mg_eval *a, const mg_eval *design, flist *L, size_t i, const fcut *src,
                            const mg_frame *wi, double depth, const mg_bbox2 *rb, double rarea, size_t m,
                            const grow_rule *rule, const mg_opt_options *o, opt_flip_report *rep, mg_error *err)
{
    static const mg_vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    mg_eval_part *pm = &a->parts[m];
    mg_vec3 nl = unit(mg_xform_rotate(&pm->inv, wi->n));
    size_t nc = pm->ncuts, ncand = 0;
    mg_vec3 *cand = malloc((nc + 6) * sizeof *cand);
    if (!cand)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t c = 0; c < nc + 6; c++) {
        mg_vec3 d = c < nc ? unit(pm->cuts[c].frame.n) : axes[c - nc];
        bool dup = fabs(mg_v3_dot(d, nl)) > 1.0 - 1e-6;
        for (size_t q = 0; q < ncand && !dup; q++)
            dup = same_dir(cand[q], d);
        if (!dup)
            cand[ncand++] = d;
    }
    mg_status st = MG_OK;
    bool kept = false;
    for (int fresh = 0; fresh < 2 && !kept && !st; fresh++) {
        trial best = {.k = -1};
        for (size_t q = 0; q < ncand && !st; q++) {
            if (has_setup(pm, cand[q]) == (fresh != 0) || (fresh && !new_setup_allowed(o, pm, cand[q])))
                continue;
            trial tr;
            grow_rule rf = *rule;
            rf.extend = fresh != 0;
            st = dir_trial(a, design, src, wi, depth, rb, rarea, m, cand[q], &rf, &tr, err);
            /* a new setup must take at least half of the residual to be worth it */
            bool worth = !fresh || tr.gain >= 0.5 * rarea;
            if (!st && tr.k >= 0 && worth && tr.score > best.score) {
                mg_shape_free(&best.W);
                mg_shape_free(&best.C);
                best = tr;
                tr = (trial){.k = -1};
            }
            mg_shape_free(&tr.W);
            mg_shape_free(&tr.C);
        }
        if (!st && best.k >= 0) {
            st = keep_trial(a, L, i, m, src->r, &best, err);
            rep->new_cuts += st == MG_OK;
            rep->new_setups += st == MG_OK && fresh;
            kept = true;
        }
        mg_shape_free(&best.W);
        mg_shape_free(&best.C);
    }
    free(cand);
    return st;
}

/* New cuts: where the residual f_i - C_i of cut i still lies in another part m, try a
 * cut on m along the same direction, from the tool's side (same plane) and from the
 * opposite side (plane at the floor), windowed to dilate(residual, 2r) (best_trial).
 * Kept only when it removes something (every rule of grow_cut holds for it). A side
 * along a direction part m is already milled from comes first (both are kept when both
 * remove something); only when they leave most of the residual (they remove less than
 * 90 % of its area), the better of the new directions the rules allow
 * (new_setup_allowed) becomes a new setup. */
static mg_status new_cuts(mg_eval *a, const mg_eval *design, flist *L, size_t norig, const grow_rule *rule,
                          const mg_opt_options *o, opt_flip_report *rep, mg_error *err)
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
        for (size_t m = 0; m < a->nparts && !st && Wr.n; m++) {
            if (m == src.part)
                continue;
            mg_eval_part *pm = &a->parts[m];
            bool kept = false;
            double taken = 0.0; /* footprint the kept cuts along existing setups remove */
            for (int fresh = 0; fresh < 2 && !(kept && taken >= 0.9 * rarea) && !st; fresh++) {
                trial best = {.k = -1};
                for (int side = 0; side < 2 && !st; side++) {
                    mg_vec3 nl = unit(mg_xform_rotate(&pm->inv, side ? mg_v3_scale(wi.n, -1.0) : wi.n));
                    if (has_setup(pm, nl) == (fresh != 0) || (fresh && !new_setup_allowed(o, pm, nl)))
                        continue;
                    trial tr;
                    grow_rule rf = *rule;
                    rf.extend = fresh != 0;
                    st = best_trial(a, design, &src, &wi, depth, rarea, &Wr, m, side, &rf, &tr, err);
                    if (!st && tr.k >= 0 && !fresh) {
                        taken += tr.gain;
                        st = keep_trial(a, L, i, m, src.r, &tr, err);
                        rep->new_cuts += st == MG_OK;
                        kept = true;
                    } else if (!st && tr.k >= 0 && tr.score > best.score) {
                        mg_shape_free(&best.W);
                        mg_shape_free(&best.C);
                        best = tr;
                        tr = (trial){.k = -1};
                    }
                    mg_shape_free(&tr.W);
                    mg_shape_free(&tr.C);
                }
                if (!st && best.k >= 0) {
                    st = keep_trial(a, L, i, m, src.r, &best, err);
                    rep->new_cuts += st == MG_OK;
                    rep->new_setups += st == MG_OK;
                    kept = true;
                }
                mg_shape_free(&best.W);
                mg_shape_free(&best.C);
            }
            if (!st && !kept) {
                /* only for overlap: a clearance alone never adds a setup */
                grow_rule r0 = *rule;
                r0.clear = 0.0;
                mg_bbox2 rb = mg_shape_bbox(&R);
                st = other_dirs(a, design, L, i, &src, &wi, depth, &rb, rarea, m, &r0, o, rep, err);
            }
        }
        mg_shape_free(&R);
        mg_shape_free(&Wr);
    }
    return st;
}

/* ---- relief by disks: the overlap no zero-gap growth removes ---- */

#define RELIEF_MAX_DISKS 24 /* per cut */
#define RELIEF_COST 1.5     /* a disk may remove at most this x r^2 of material only its part holds */
#define RELIEF_BUDGET (0.99 * MG_TAU_DEFAULT) /* mm^3 of gap all relief disks may open; the exact V decides the fit */
/* Rounds of the relief pass: in round q a disk may open at most relief_ratio[q] mm^3 of
 * gap per mm^3 of overlap it removes, so that the budget goes to the cheapest relief
 * first, whichever cut it is on (in file order alone, the first cuts spent it on
 * overlap that a later cut relieves for less: daimochi-tsugi). */
static const double relief_ratio[] = {2.0, 8.0, INFINITY};
#define RELIEF_PAD 0.02     /* mm: the disk's radius over r, so that erode(C, r) keeps its centre */

/* The point of R (its loops' vertices and segment midpoints) farthest outside the mill
 * path g, with the unit direction from g to it (the SDF gradient); the first such point
 * in loop order on a tie. The SDF is 1-Lipschitz, so a point within d of a point already
 * measured at s cannot lie farther than s + d: such points (most of a densely flattened
 * loop) are not measured unless that bound comes within FAR_SLACK of the best (the
 * rounding of a measured SDF is far below it), and the same point wins. */
#define FAR_SLACK 1e-9 /* mm */
static double farthest_point(const mg_shape *R, const mg_shape *g, mg_vec2 *q, mg_vec2 *dir)
{
    double best = -INFINITY, dlast = 0.0;
    mg_vec2 last = {0, 0};
    bool have = false;
    for (size_t l = 0; l < R->n; l++) {
        const mg_loop *lp = &R->loops[l];
        for (size_t v = 0; v < lp->n; v++) {
            const mg_vertex *a = &lp->v[v], *b = &lp->v[(v + 1) % lp->n];
            mg_vec2 pts[2] = {{a->x, a->y}, {0.5 * (a->x + b->x), 0.5 * (a->y + b->y)}};
            for (int t = 0; t < (a->bulge == 0.0 ? 2 : 1); t++) {
                if (have && dlast + hypot(pts[t].x - last.x, pts[t].y - last.y) < best - FAR_SLACK)
                    continue; /* cannot beat the best */
                mg_vec2 gr;
                double d = mg_shape_sdf(g, pts[t], &gr);
                last = pts[t];
                dlast = d;
                have = true;
                if (d > best) {
                    best = d;
                    *q = pts[t];
                    *dir = gr;
                }
            }
        }
    }
    return best;
}

/* Lower edge of layer i (between its height and the one below; the range's floor for
 * the lowest), and its thickness. */
static double layer_floor(const layers *l, size_t i)
{
    return i == 0 ? l->lo : 0.5 * (l->v[i - 1].h + l->v[i].h);
}

static double layer_w(const layers *l, size_t i)
{
    double top = i + 1 < l->n ? 0.5 * (l->v[i].h + l->v[i + 1].h) : l->hi;
    return top - layer_floor(l, i);
}

static double area_in(const mg_shape *X, const mg_shape *S, const mg_shape *minus, mg_status *st, mg_error *err)
{
    if (!S->n || *st)
        return 0.0;
    mg_shape T = {0};
    *st = mg_shape_boolean(X, S, MG_BOOL_INTERSECTION, &T, err);
    if (!*st && T.n && minus->n)
        *st = mg_shape_boolean_into(&T, minus, MG_BOOL_DIFFERENCE, err);
    double v = !*st && T.n ? mg_shape_area(&T) : 0.0;
    mg_shape_free(&T);
    return v;
}

/* Where a relief disk X goes: the floor *zf (cut frame) just below the lowest layer in
 * which X meets the overlap, and the volume of material only part k holds that a prism
 * of X from there to the tool removes (*cost, mm^3), with the overlap it removes (*gain).
 * `done` (may be empty): what the cut already removes. The sums stop once *cost exceeds
 * `cap` (the budget left: the disk is refused whatever the rest adds, every term being
 * >= 0). */
static mg_status disk_place(const layers *l, const mg_shape *X, const mg_shape *done, double cap, double *zf,
                            double *cost, double *gain, mg_error *err)
{
    mg_status st = MG_OK;
    size_t i0 = l->n;
    for (size_t i = 0; i < l->n && i0 == l->n && !st; i++)
        if (area_in(X, &l->v[i].I, done, &st, err) > 1e-5)
            i0 = i;
    *zf = i0 < l->n ? layer_floor(l, i0) : l->hi;
    *cost = *gain = 0.0;
    for (size_t i = i0; i < l->n && !st && !(*cost > cap); i++) {
        *cost += area_in(X, &l->v[i].U, done, &st, err) * layer_w(l, i);
        *gain += area_in(X, &l->v[i].I, done, &st, err) * layer_w(l, i);
    }
    return st;
}

/* Relief of cut L->c[ci] (one pass): the overlap P that part k still has near the cut
 * (its window, the cut's heights) is covered by disks of radius r, each with its rim on
 * the point of P farthest from the mill path and its centre towards the path (a dogbone:
 * at a 90 degree corner it removes 0.57 r^2 beyond the walls, the least any r-disk
 * holding the corner can). A disk reaches down only to the lowest layer where it meets
 * the overlap: at the cut's floor it joins the cut, above it becomes a new prism along
 * the same direction (same setup, named like a new cut). A disk is kept while the
 * material only part k holds that it removes (a gap) fits in *budget (mm^3), which it
 * then uses up, and is at most `ratio` times the overlap it removes (both over the
 * layers from its floor up; *gained adds up the overlap of the disks kept). A union of
 * r-disks and an r-open region is r-open, so every cut stays millable. *grew: some disk
 * was kept. */
static mg_status relief_disks(mg_eval *a, const mg_eval *design, flist *L, size_t ci, const grow_rule *rule,
                              double ratio, double *budget, double *gained, bool *grew, bool *again, mg_error *err)
{
    *grew = false;
    *again = false;
    fcut c = L->c[ci];
    double r = c.r;
    if (c.W.n == 0)
        return MG_OK;
    mg_bbox2 b = mg_shape_bbox(&c.W);
    mg_shape box = {0}, U = {0}, P = {0}, g = {0}, disk0 = {0}, taken = {0};
    layers lay = {0};
    grow_rule r0 = *rule;
    mg_status st = mg_shape_rect(b.minx - 1.0, b.miny - 1.0, b.maxx + 1.0, b.maxy + 1.0, &box, err);
    if (!st)
        st = unsafe_region(a, design, false, c.part, c.idx, &box, &r0, &U, NULL, &P, &lay, err);
    if (!st && P.n)
        st = mg_shape_boolean_into(&P, &c.W, MG_BOOL_INTERSECTION, err);
    if (!st && P.n)
        st = mg_shape_circle(r + RELIEF_PAD, &disk0, err);
    if (!st && P.n)
        st = mg_shape_copy(&taken, &a->parts[c.part].cuts[c.idx].shape, err);
    int it = 0;
    bool g_stale = true;
    for (; it < RELIEF_MAX_DISKS && !st && P.n; it++) {
        mg_shape R = {0}, X = {0}, N = {0};
        st = mg_shape_boolean(&P, &taken, MG_BOOL_DIFFERENCE, &R, err);
        bool done = st || R.n == 0 || mg_shape_area(&R) < 1e-4;
        if (!done && g_stale) { /* the mill path of what the cut takes so far */
            mg_shape_free(&g);
            st = taken.n ? mg_shape_erode(&taken, r, &g, err) : MG_OK;
            g_stale = false;
        }
        done = done || st || g.n == 0;
        mg_vec2 q = {0, 0}, dir = {0, 0};
        if (!done)
            done = !(farthest_point(&R, &g, &q, &dir) > 0.0);
        if (!done) {
            double A[2][2] = {{1, 0}, {0, 1}};
            mg_vec2 ctr = {q.x - dir.x * (r - RELIEF_PAD), q.y - dir.y * (r - RELIEF_PAD)};
            st = opt_shape_xform(&disk0, A, ctr, &X, err);
        }
        /* the area test decides alone, before the layers are summed, when the verdict
         * needs no cost for a later round: none comes after an unbounded ratio (and
         * cost > inf * gain never holds), or this cut runs again anyway */
        bool area_first = !done && !st && (isinf(ratio) || *again);
        bool too_big = area_first && area_in(&X, &U, &taken, &st, err) > RELIEF_COST * r * r;
        double zf = 0.0, cost = 0.0, gain = 0.0;
        if (!done && !st && !too_big)
            st = disk_place(&lay, &X, &taken, *budget, &zf, &cost, &gain, err);
        bool reject = !done && !st &&
                      (too_big || cost > *budget || cost > ratio * gain ||
                       (!area_first && area_in(&X, &U, &taken, &st, err) > RELIEF_COST * r * r));
        if (reject && !st) /* too dear: the overlap under this disk stays, try the next point */
            st = mg_shape_boolean_into(&P, &X, MG_BOOL_DIFFERENCE, err);
        if (reject && cost <= *budget && cost > ratio * gain)
            *again = true; /* a later round, with a higher ratio, may take it */
        done = done || st;
        mg_prism *pr = &a->parts[c.part].cuts[c.idx];
        bool join = zf <= pr->zlo + 1e-6;
        if (reject) {
            mg_shape_free(&R);
            mg_shape_free(&X);
            continue;
        }
        if (!done)
            st = mg_shape_boolean(join ? &pr->shape : &taken, &X, MG_BOOL_UNION, &N, err);
        if (!done && !st && join) {
            mg_shape_free(&pr->shape);
            pr->shape = N;
            N = (mg_shape){0};
            pr->bbox = mg_shape_bbox(&pr->shape);
        } else if (!done && !st) {
            /* a prism of the disk from zf: a new cut of part k along the same direction */
            mg_eval_part *pk = &a->parts[c.part];
            mg_frame fr = pk->cuts[c.idx].frame; /* add_prism moves the cuts */
            double top, bot; /* the plane on the stock face the bit enters from */
            mg_stock_extent(&pk->src->stock, &fr, &top, &bot);
            fr.origin = mg_v3_add(fr.origin, mg_v3_scale(fr.n, top));
            st = add_prism(pk, &fr, top - zf, err);
            if (!st)
                st = fpush(L, err);
            if (!st) {
                mg_prism *np = &pk->cuts[pk->ncuts - 1];
                st = mg_shape_copy(&np->shape, &X, err);
                np->bbox = mg_shape_bbox(&np->shape);
                fcut *fc = &L->c[L->n - 1];
                *fc = (fcut){.part = c.part, .idx = pk->ncuts - 1, .r = r, .isnew = true, .disk = true, .from = ci};
                if (!st)
                    st = mg_shape_copy(&fc->W, &X, err);
            }
        }
        if (!done && !st && join)
            st = mg_shape_boolean_into(&taken, &X, MG_BOOL_UNION, err);
        else if (!done && !st) {
            mg_shape_free(&taken);
            taken = N;
            N = (mg_shape){0};
        }
        if (!done && !st) {
            *budget -= cost;
            *gained += gain;
            *grew = true;
            g_stale = true;
        }
        mg_shape_free(&R);
        mg_shape_free(&X);
        mg_shape_free(&N);
        if (done)
            break;
    }
    if (it == RELIEF_MAX_DISKS)
        *again = true; /* stopped at the cap, not for want of overlap */
    mg_shape_free(&box);
    mg_shape_free(&U);
    mg_shape_free(&P);
    mg_shape_free(&g);
    mg_shape_free(&disk0);
    mg_shape_free(&taken);
    layers_free(&lay);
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

/* The stage's working state between its steps (flip.h): the joint being grown and the
 * cuts it works on, so that the relief pass continues the plain result instead of
 * growing it again from MO. */
struct opt_flip_state {
    const mg_joint *j;
    mg_eval *a, *design;
    flist L;
    grow_rule rule;
    bool own_memo;
    bool settled; /* the last pass of the growth grew nothing (run_passes) */
    opt_flip_report rep;
};

void opt_flip_state_free(opt_flip_state *s)
{
    if (!s)
        return;
    for (size_t i = 0; i < s->L.n; i++)
        mg_shape_free(&s->L.c[i].W);
    free(s->L.c);
    mg_eval_free(s->a);
    mg_eval_free(s->design);
    if (s->own_memo)
        mg_memo_free(s->rule.memo);
    free(s);
}

mg_status opt_flip_grow(const mg_joint *j, double r, const mg_opt_options *o, mg_memo *memo, opt_flip_state **out,
                        mg_error *err)
{
    *out = NULL;
    opt_flip_state *s = calloc(1, sizeof *s);
    if (!s)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    s->j = j;
    s->own_memo = memo == NULL;
    s->rule = (grow_rule){o->clearance, memo ? memo : mg_memo_new(FLIP_MEMO_VERTS), false};
    if (!s->rule.memo) {
        free(s);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    flist *L = &s->L;
    mg_status st = mg_eval_new(j, r, MG_CUTS_OPENED, 0.0, &s->a, err); /* cuts = open(f_i, r_i): MO */
    if (!st)
        st = mg_eval_new(j, 0.0, MG_CUTS_DESIGN, 0.0, &s->design, err);
    mg_eval_set_memo(s->a, s->rule.memo);
    mg_eval_set_memo(s->design, s->rule.memo);
    for (size_t k = 0; k < j->nparts && !st; k++)
        for (size_t c = 0; c < j->parts[k].ncuts && !st; c++) {
            double rc = mg_cut_radius(j, &j->parts[k].cuts[c], r);
            const mg_shape *f = &s->design->parts[k].cuts[c].shape;
            if (!(rc > 0.0) || f->n == 0)
                continue;
            st = fpush(L, err);
            if (st)
                break;
            fcut *fc = &L->c[L->n - 1];
            fc->part = k;
            fc->idx = c;
            fc->r = rc;
            st = mg_shape_dilate(f, 2.0 * rc, &fc->W, err);
        }
    size_t norig = L->n;
    if (!st)
        st = run_passes(s->a, s->design, L, FLIP_PASSES, true, &s->rule, o, &s->rep, NULL, &s->settled, err);
    if (!st && !o->no_new_cuts) {
        st = new_cuts(s->a, s->design, L, norig, &s->rule, o, &s->rep, err);
        if (!st && L->n > norig)
            st = run_passes(s->a, s->design, L, 2, false, &s->rule, o, &s->rep, NULL, &s->settled, err);
    }
    if (st) {
        opt_flip_state_free(s);
        return st;
    }
    *out = s;
    return MG_OK;
}

/* Before round q > 0 of the relief: the overlap still to remove (the state's exact
 * overlap before the relief less what the disks kept so far took) would cost more than
 * the budget left at the ratio of the round before. A disk the later rounds take costs
 * more than that ratio (else the round before had taken it: a disk's cost, the material
 * only its part holds, only grows as other disks go in, and its gain only shrinks), so
 * the rounds cannot remove that overlap and the result cannot assemble: the relief
 * stops. RELIEF_HOPE is the margin on that estimate (the zero-gap pass after the disks
 * takes overlap for nothing; measured on the dataset: docs/optimize.md, "Fits"). */
#define RELIEF_LEFT_EPS 0.5 /* mm^3: overlap below this may still assemble (fit.c) */
#define RELIEF_HOPE 1.5
static bool relief_hopeless(double overlap, double gained, size_t q, double budget)
{
    if (q == 0 || !isfinite(overlap))
        return false;
    double left = overlap - gained;
    return left > RELIEF_LEFT_EPS && relief_ratio[q - 1] * left > RELIEF_HOPE * budget;
}

mg_status opt_flip_relieve(opt_flip_state *s, const mg_opt_options *o, double overlap, opt_relief_outcome *out,
                           mg_error *err)
{
    /* the overlap that no zero-gap growth removes: disks on each cut (a little gap for
     * no overlap), the cheapest per mm^3 of overlap first (relief_ratio), then the
     * zero-gap rule again */
    *out = OPT_RELIEF_CHANGED;
    double budget = RELIEF_BUDGET, gained = 0.0;
    mg_status st = MG_OK;
    size_t n = s->L.n, np = s->a->nparts, kept = 0;
    /* a cut runs again in the next round only when a disk waited for a higher ratio
     * (overlap only shrinks and gaps only grow, so nothing else changes its verdict) */
    bool *again = malloc((n + np + 1) * sizeof *again);
    if (!again)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    bool *changed = again + n; /* parts a disk went into */
    for (size_t i = 0; i < n; i++)
        again[i] = true;
    for (size_t k = 0; k < np; k++)
        changed[k] = false;
    size_t nq = sizeof relief_ratio / sizeof relief_ratio[0];
    for (size_t q = 0; q < nq && !st && *out == OPT_RELIEF_CHANGED; q++) {
        if (relief_hopeless(overlap, gained, q, budget)) {
            *out = OPT_RELIEF_HOPELESS;
            break;
        }
        for (size_t i = 0; i < n && !st; i++) {
            if (!again[i])
                continue;
            bool grew = false;
            st = relief_disks(s->a, s->design, &s->L, i, &s->rule, relief_ratio[q], &budget, &gained, &grew,
                              &again[i], err);
            s->rep.relieved += grew;
            kept += grew;
            if (grew)
                changed[s->L.c[i].part] = true;
        }
    }
    /* the zero-gap rule again, on the parts the disks changed when the growth had
     * settled (run_passes); nothing to do when no disk went in */
    if (!st && *out == OPT_RELIEF_CHANGED && kept == 0 && s->settled)
        *out = OPT_RELIEF_SAME;
    if (!st && *out == OPT_RELIEF_CHANGED)
        st = run_passes(s->a, s->design, &s->L, 1, false, &s->rule, o, &s->rep, s->settled ? changed : NULL, NULL,
                        err);
    free(again);
    return st;
}

mg_status opt_flip_write(const opt_flip_state *s, mg_joint *out, opt_flip_report *rep, mg_error *err)
{
    const flist *L = &s->L;
    const mg_eval *a = s->a;
    *rep = s->rep;
    /* write every cut back as dilate(erode(C), r) (or open(profile, r) when nothing is
     * millable: it removes nothing), then the new cuts */
    mg_status st = MG_OK;
    for (size_t i = 0; i < L->n && !st; i++) {
        const fcut *c = &L->c[i];
        mg_csg *prof = NULL;
        st = final_profile(&a->parts[c->part].cuts[c->idx].shape, c->r, &prof, err);
        if (st)
            break;
        if (c->isnew) {
            const fcut *root = &L->c[c->from]; /* a relief disk's source may be a new cut */
            while (root->isnew)
                root = &L->c[root->from];
            if (prof)
                st = append_new_cut(s->j, a, out, c, root, prof, err);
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
    return st;
}

mg_status opt_flip(const mg_joint *j, double r, const mg_opt_options *o, bool relief, mg_joint *out, opt_flip_report *rep,
                   mg_error *err)
{
    memset(rep, 0, sizeof *rep);
    opt_flip_state *s = NULL;
    mg_status st = opt_flip_grow(j, r, o, NULL, &s, err);
    opt_relief_outcome ro;
    if (!st && relief)
        st = opt_flip_relieve(s, o, INFINITY, &ro, err);
    if (!st)
        st = opt_flip_write(s, out, rep, err);
    opt_flip_state_free(s);
    return st;
}
