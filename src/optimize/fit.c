/* "Fits" as the optimiser's target (docs/optimize.md, "Fits"): the flip-open result
 * must assemble (mg_assembly_check on the result as written: no pair overlaps by more
 * than the check's tolerance at any step of the states, the assembled state included)
 * and have V < tau (with a clearance: no overlap). When the plain result does not fit,
 * the optimiser keeps working, in this order, until one fits:
 *   1. the relief pass (flip.c, relief_disks): the overlap that no zero-gap growth
 *      removes is covered by r-disks (dogbones) with their own floors, within a gap
 *      budget;
 *   2. smaller bits (o->bits, largest first): the cuts whose design the bit leaves most
 *      material of (area of design - open(design, r)) get the smaller bit: all of them
 *      first (when that does not fit, the bit is passed over), then one at a time, most
 *      first, until it fits (the fewest bit changes), each tried plain and with the
 *      relief pass.
 * An attempt that fits is done only when it also locks wherever the design does (lock.c:
 * the interlock check at state 0); when the first that fits does not, the smaller bits
 * are tried on the cuts of the free part and of the part that holds it in the design.
 * The best attempt is kept (done, then fits, then V < tau, then assembles, then the
 * smallest V; better()) and the report says why it does not fit or lock when none does. */
#include "migumi/analysis.h"
#include "migumi/eval.h"
#include "optimize/flip.h"
#include "optimize/lock.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FIT_OVERLAP_EPS 0.5 /* mm^3: the assembly check's tolerance, per pair and step */

typedef struct attempt {
    mg_joint *joint;
    opt_flip_report fr;
    mg_model_eval ev;
    mg_assembly_report as;
    bool fits;
    opt_lock lock; /* tested when it fits */
    size_t bit_changes;
    bool relief;
} attempt;

/* mm^3: a gap above this in the best attempt makes the optimiser try without new cuts */
#define NEW_CUT_GAP_EPS 1.0

static void attempt_free(attempt *a)
{
    mg_joint_free(a->joint);
    memset(a, 0, sizeof *a);
}

/* fits and locks where the design does: nothing left to do */
static bool done(const attempt *a)
{
    return a->fits && opt_lock_ok(&a->lock);
}

/* better: done, then fits, then V < tau, then (among those) assembles, then the smaller
 * V (an attempt that assembles only by opening a gap beyond tau is no better) */
static bool better(const attempt *a, const attempt *b)
{
    if (!b->joint)
        return true;
    if (done(a) != done(b))
        return done(a);
    if (a->fits != b->fits)
        return a->fits;
    if (a->ev.coupled != b->ev.coupled)
        return a->ev.coupled;
    if (a->ev.coupled && a->as.ok != b->as.ok)
        return a->as.ok;
    return a->ev.violation < b->ev.violation - 1e-9;
}

/* Evaluate the flip state fs (grown from src, the design with its bits assigned), after
 * its relief pass with `relief` (the plain attempt's state, continued: the relief pass
 * follows the same growth). With a clearance, the gap is the requested fit up to gap0
 * (the plain attempt's gap, INFINITY for the plain attempt itself) plus tau: a relief
 * that opens more does not fit. overlap0: the plain attempt's overlap (the relief stops
 * when it cannot remove it). *made: false when the relief left the state as the plain
 * attempt had it (the same attempt again) or stopped (it cannot fit): no attempt then. */
static mg_status run_attempt(opt_flip_state *fs, const mg_joint *src, const mg_eval *design, opt_lock_ctx *lk,
                             double r, const mg_opt_options *o, bool relief, double gap0, double overlap0, attempt *at,
                             bool *made, mg_error *err)
{
    memset(at, 0, sizeof *at);
    *made = false;
    at->relief = relief;
    opt_relief_outcome ro = OPT_RELIEF_CHANGED;
    mg_status st = relief ? opt_flip_relieve(fs, o, overlap0, &ro, err) : MG_OK;
    if (st || ro != OPT_RELIEF_CHANGED)
        return st;
    at->joint = mg_joint_clone(src);
    if (!at->joint)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    *made = true;
    at->joint->tool_radius = r; /* the output is made for this bit: check/mesh default to it */
    st = opt_flip_write(fs, at->joint, &at->fr, err);
    mg_coupling_opts co = mg_coupling_opts_default(); /* Omega with its margin, as check and bench */
    co.voxels = 8;                                     /* the voxel figures are not used */
    if (!st)
        st = mg_evaluate_model(at->joint, design, r, &co, false, &at->ev, err);
    mg_assembly_opts ao = mg_assembly_opts_default();
    ao.memo = mg_eval_memo(design); /* the evaluation's sections and overlaps, as far as they match */
    if (!st)
        st = mg_assembly_check(at->joint, &ao, &at->as, err);
    if (!st)
        at->fits = at->as.ok && (o->clearance > 0.0 ? at->ev.overlap < FIT_OVERLAP_EPS && at->ev.gap < gap0 + MG_TAU_DEFAULT
                                                    : at->ev.coupled);
    if (!st && at->fits)
        st = opt_lock_test(lk, at->joint, &at->lock, err);
    return st;
}

/* Keep `at` as the best so far (or drop it). */
static void consider(attempt *best, attempt *at)
{
    if (better(at, best)) {
        attempt_free(best);
        *best = *at;
        memset(at, 0, sizeof *at);
    } else {
        attempt_free(at);
    }
}

/* The plain attempt on src, then (while none fits) the relief pass continuing it; the
 * better into *best. *gap_plain (may be NULL; then no progress lines): gets the plain
 * attempt's gap, which then bounds the relief's. */
static mg_status plain_and_relief(const mg_joint *src, const mg_eval *design, opt_lock_ctx *lk, double r,
                                  const mg_opt_options *o, double gap0, double *gap_plain, size_t bit_changes,
                                  attempt *best, mg_error *err)
{
    opt_flip_state *fs = NULL;
    if (o->progress && gap_plain)
        o->progress(o->progress_user, "fit: flip", 0, 1, 0.0);
    mg_status st = opt_flip_grow(src, r, o, mg_eval_memo(design), &fs, err);
    /* the relief pass only when this plain attempt does not fit (it cannot give back a
     * feature that locks; *best may hold an earlier attempt that fits but does not lock) */
    bool plain_fits = false;
    double overlap0 = INFINITY;
    for (int relief = 0; relief < 2 && !st && !done(best) && !plain_fits; relief++) {
        if (o->progress && gap_plain && relief)
            o->progress(o->progress_user, "fit: relief pass", 0, 1, 0.0);
        attempt at;
        bool made = false;
        st = run_attempt(fs, src, design, lk, r, o, relief != 0, gap0, overlap0, &at, &made, err);
        if (!made)
            break; /* the relief changed nothing, or cannot fit */
        at.bit_changes = bit_changes;
        plain_fits = !st && at.fits;
        if (!st && !relief && gap_plain)
            *gap_plain = gap0 = at.ev.gap;
        if (!st && !relief)
            overlap0 = at.ev.overlap;
        if (!st)
            consider(best, &at);
        else
            attempt_free(&at);
    }
    opt_flip_state_free(fs);
    return st;
}

typedef opt_lock_cut cand; /* residual: mm^2, design - open(design, r) */

static int cand_cmp(const void *pa, const void *pb)
{
    const cand *a = pa, *b = pb;
    if (a->residual != b->residual)
        return a->residual > b->residual ? -1 : 1;
    if (a->part != b->part)
        return a->part < b->part ? -1 : 1;
    return a->cut < b->cut ? -1 : a->cut > b->cut;
}

/* Cuts that the bit in force leaves material of, most first. */
static mg_status bit_candidates(const mg_joint *j, double r, const mg_eval *design, cand **out, size_t *n,
                                mg_error *err)
{
    *out = NULL;
    *n = 0;
    mg_eval *mo = NULL;
    mg_status st = mg_eval_new(j, r, MG_CUTS_OPENED, 0.0, &mo, err);
    size_t total = 0;
    for (size_t k = 0; k < j->nparts; k++)
        total += j->parts[k].ncuts;
    cand *c = st ? NULL : calloc(total + 1, sizeof *c);
    if (!st && !c)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0; k < j->nparts && !st; k++)
        for (size_t q = 0; q < j->parts[k].ncuts && !st; q++) {
            mg_shape R = {0};
            st = mg_shape_boolean(&design->parts[k].cuts[q].shape, &mo->parts[k].cuts[q].shape, MG_BOOL_DIFFERENCE,
                                  &R, err);
            double area = R.n ? mg_shape_area(&R) : 0.0;
            mg_shape_free(&R);
            if (!st && area > 1e-3)
                c[(*n)++] = (cand){k, q, area};
        }
    mg_eval_free(mo);
    if (st) {
        free(c);
        *n = 0;
        return st;
    }
    qsort(c, *n, sizeof *c, cand_cmp);
    *out = c;
    return MG_OK;
}

static void fill_report(const attempt *at, double r, const mg_opt_options *o, mg_joint_opt_report *rep)
{
    memset(rep, 0, sizeof *rep);
    rep->flip_passes = at->fr.passes;
    rep->flip_grown = at->fr.grown;
    rep->flip_new_cuts = at->fr.new_cuts;
    rep->fit_checked = true;
    rep->assembles = at->as.ok;
    rep->fits = at->fits;
    rep->fit_overlap = at->ev.overlap;
    rep->fit_gap = at->ev.gap;
    rep->fit_violation = at->ev.violation;
    rep->fit_deviation = at->ev.deviation;
    rep->assembly_overlap = at->as.collision ? at->as.overlap : at->as.max_overlap;
    rep->relief = at->relief;
    rep->bit_changes = at->bit_changes;
    rep->new_setups = at->fr.new_setups;
    if (at->fits)
        return;
    const mg_joint *j = at->joint;
    const char *pa = at->as.a < j->nparts && j->parts[at->as.a].name ? j->parts[at->as.a].name : "?";
    const char *pb = at->as.b < j->nparts && j->parts[at->as.b].name ? j->parts[at->as.b].name : "?";
    if (!at->as.has_states)
        snprintf(rep->fit_reason, sizeof rep->fit_reason, "the joint has no assembly states to check");
    else if (at->as.collision) {
        char where[96];
        mg_assembly_where(&at->as, where, sizeof where);
        snprintf(rep->fit_reason, sizeof rep->fit_reason,
                 "%s and %s still overlap by %.3g mm^3 (%s): no cut "
                 "direction the setup rules allow reaches that material at r = %g mm%s",
                 pa, pb, at->as.overlap, where, r,
                 o->nbits ? " or with the smaller bits" : " (allow a smaller bit with --bits)");
    }
    else if (!at->as.separated)
        snprintf(rep->fit_reason, sizeof rep->fit_reason, "the parts are not apart at the last assembly state");
    else if (o->clearance > 0.0)
        snprintf(rep->fit_reason, sizeof rep->fit_reason, "an overlap of %.3g mm^3 remains", at->ev.overlap);
    else
        snprintf(rep->fit_reason, sizeof rep->fit_reason, "V = %.4g mm^3 is not below tau = %g mm^3",
                 at->ev.violation, MG_TAU_DEFAULT);
}

/* Attempts with the k first candidates on bit b: plain, then with the relief pass. */
static mg_status try_bits(const mg_joint *j, const mg_eval *design, opt_lock_ctx *lk, double r,
                          const mg_opt_options *o, double b, const cand *c, size_t k, double gap0, attempt *best,
                          mg_error *err)
{
    mg_joint *src = mg_joint_clone(j);
    if (!src)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t q = 0; q < k; q++)
        src->parts[c[q].part].cuts[c[q].cut].radius = b;
    mg_status st = plain_and_relief(src, design, lk, r, o, gap0, NULL, k, best, err);
    mg_joint_free(src);
    return st;
}

mg_status opt_fit(const mg_joint *j, double r, const mg_opt_options *o, mg_joint **out, mg_joint_opt_report *rep,
                  mg_error *err)
{
    *out = NULL;
    mg_eval *design = NULL;
    mg_status st = mg_eval_new(j, 0.0, MG_CUTS_DESIGN, 0.0, &design, err);
    /* one memo for the flip states, the design and the evaluations of every attempt
     * (the caller's, when it gives one: the benchmark's, which evaluates the result) */
    mg_memo *memo = st ? NULL : o->memo ? o->memo : mg_memo_new(FLIP_MEMO_VERTS);
    if (!st && !memo)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_eval_set_memo(design, memo);
    attempt best = {0};
    double gap0 = INFINITY;
    opt_lock_ctx lk;
    opt_lock_ctx_init(&lk, j);
    if (!st)
        st = plain_and_relief(j, design, &lk, r, o, gap0, &gap0, 0, &best, err);
    /* New cuts on mating parts can open a gap that the plain growth would not (a thin key
     * cut to fit two holes): when the best attempt has a gap, without them is a candidate. */
    if (!st && !best.fits && !o->no_new_cuts && best.joint && best.ev.gap > NEW_CUT_GAP_EPS) {
        mg_opt_options plain = *o;
        plain.no_new_cuts = true;
        opt_flip_state *fs = NULL;
        attempt at = {0};
        st = opt_flip_grow(j, r, &plain, mg_eval_memo(design), &fs, err);
        bool made = false;
        if (!st)
            st = run_attempt(fs, j, design, &lk, r, &plain, false, gap0, INFINITY, &at, &made, err);
        opt_flip_state_free(fs);
        if (!st)
            consider(&best, &at);
        else
            attempt_free(&at);
    }
    cand *c = NULL, *lc = NULL;
    size_t nc = 0, nl = 0;
    if (!st && !done(&best) && (o->nbits || best.fits))
        st = bit_candidates(j, r, design, &c, &nc, err);
    /* it fits but does not lock: the cuts of the free part and of the part that holds it */
    if (!st && c && best.fits && !done(&best)) {
        lc = malloc((nc + 1) * sizeof *lc);
        if (!lc)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        else
            nl = opt_lock_cuts(&best.lock, c, nc, lc);
    }
    const cand *cb = lc && nl ? lc : c; /* the cuts the smaller bits go to */
    size_t nb = lc && nl ? nl : nc;
    double *bits = NULL;
    if (!st && !done(&best) && o->nbits) {
        bits = malloc(o->nbits * sizeof *bits);
        if (!bits)
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        for (size_t i = 0; bits && i < o->nbits; i++)
            bits[i] = o->bits[i];
        /* largest first: the fewest changes to the smallest bit the joint needs */
        for (size_t i = 0; bits && i < o->nbits; i++)
            for (size_t q = i + 1; q < o->nbits; q++)
                if (bits[q] > bits[i]) {
                    double t = bits[i];
                    bits[i] = bits[q];
                    bits[q] = t;
                }
    }
    for (size_t bi = 0; bits && bi < o->nbits && !st && !done(&best); bi++) {
        if (!(bits[bi] > 0.0) || !(bits[bi] < r))
            continue;
        /* every candidate on this bit first: when even that does not fit (and lock), fewer
         * will not (in practice) and the bit is passed over; else the fewest changes */
        if (nb == 0)
            continue;
        if (o->progress)
            o->progress(o->progress_user, "fit: smaller bit", (int)nb, (int)nb, 0.0);
        attempt all = {0};
        st = try_bits(j, design, &lk, r, o, bits[bi], cb, nb, gap0, &all, err);
        bool all_fits = done(&all);
        if (!st)
            consider(&best, &all);
        else
            attempt_free(&all);
        if (st || !all_fits)
            continue;
        /* the fewest changes by bisection: k cuts on this bit is the top k of cb, so a k
         * that fits (and locks) makes every larger k fit in practice; lo..hi brackets the
         * fewest, hi fits (nb: `all`) */
        attempt fewest = {0};
        size_t lo = 1, hi = nb;
        while (lo < hi && !st) {
            size_t k = lo + (hi - lo) / 2;
            if (o->progress)
                o->progress(o->progress_user, "fit: smaller bit", (int)k, (int)nb, 0.0);
            attempt t = {0};
            st = try_bits(j, design, &lk, r, o, bits[bi], cb, k, gap0, &t, err);
            if (!st && done(&t)) {
                attempt_free(&fewest);
                fewest = t;
                hi = k;
            } else {
                attempt_free(&t);
                lo = k + 1;
            }
        }
        if (!st && done(&fewest)) {
            attempt_free(&best);
            best = fewest;
        } else {
            attempt_free(&fewest);
        }
    }
    /* the verdict of a result that does not fit too, for the report */
    if (!st && best.joint && !best.lock.tested)
        st = opt_lock_test(&lk, best.joint, &best.lock, err);
    if (!st && rep) {
        fill_report(&best, r, o, rep);
        opt_lock_fill(&best.lock, rep);
        if (best.fits && !done(&best)) { /* the cuts whose rounding freed the part, as it is now */
            free(lc);
            lc = malloc((nc + 1) * sizeof *lc);
            nl = lc && c ? opt_lock_cuts(&best.lock, c, nc, lc) : 0;
            opt_lock_reason(&best.lock, best.joint, r, lc, nl, o->bits, o->nbits, rep->lock_reason,
                            sizeof rep->lock_reason);
        }
    }
    free(bits);
    free(c);
    free(lc);
    opt_lock_ctx_free(&lk);
    mg_eval_free(design);
    if (memo != o->memo)
        mg_memo_free(memo);
    if (st) {
        attempt_free(&best);
        return st;
    }
    *out = best.joint;
    return MG_OK;
}
