/* Internal to src/optimize: the joint-level guard of the gradient method (joint_guard.c). */
#ifndef MG_OPT_JOINT_GUARD_H
#define MG_OPT_JOINT_GUARD_H

#include "migumi/optimize.h"

/* The voxel grid bench evaluates with (mg_bench_opts_default): it sets the coupling
 * margin (2 r + one voxel), so the guard measures V exactly as bench does. */
#define OPT_GUARD_VOXELS 32

/* The slice stage's other candidates for a cut, beside the one it chose (docs/optimize.md
 * §2 step 9): the ramped descent's paths, the restart's (the descent from the baseline
 * at the target radius; with the ODF initialisation it runs on every slice, also where
 * the ramped descent won there), the seed (a cut with a seed: its region) and ODF at the
 * target radius. The slice V that chose among them on the representative plane is a
 * proxy for the 3D V, so the guard judges them again by the exact 3D V. */
enum { OPT_ALT_DESCENT, OPT_ALT_RESTART, OPT_ALT_SEED, OPT_ALT_ODF, OPT_ALT_AIR, OPT_ALT_N };
/* OPT_ALT_AIR, a design cut's air opening open((R - S) ∪ f, r) ∩ R0 (S its part's bare
 * stock: the bit may also move in the air outside the stock, issue #15 Deliver 1), is
 * tried only after the search over the others has ended, from its result, so it can
 * only lower V further. */

/* Per unit u (the model's cuts, part by part, in cut order): alt[u * OPT_ALT_N + t] the
 * profile of candidate t (millable as written on its own: a dilated path), NULL where
 * there is none or it equals the chosen cut; slice[u] the slice set whose run gave it
 * (-1: none), so that the cuts of one slice can switch together. */
typedef struct opt_guard_alts {
    size_t n;
    mg_csg **alt;
    long *slice;
} opt_guard_alts;
void opt_guard_alts_free(opt_guard_alts *a);

/* *model is the gradient method's result for the design j0: every part holds j0's cuts
 * in j0's order, then the cuts it added (seeded on mating parts). Replace it by the
 * combination, per cut, of {its gradient cut, its MO cut (open(profile, r_i)), its
 * candidates in alts (may be NULL)} and, for an added cut, also {dropped}, with the
 * lowest exact 3D V against the design (ties: the lower D). The search starts from the
 * best uniform choice (every cut the same kind) and makes passes of switches, of a
 * slice set's cuts together and of single cuts; then once more with the air openings.
 * So V(*model) <= V(MO) and <= the V of every uniform choice but the air's. With with_odf, the ODF model (mg_baseline), whole, replaces
 * that choice when it is millable as written and better (V, then D). memo (may be
 * NULL): the exact sections' memo the evaluations share (results do not change). Fills
 * rep->guard_*. */
mg_status opt_joint_guard(const mg_joint *j0, double r, bool with_odf, const opt_guard_alts *alts,
                          struct mg_memo *memo, mg_joint **model, mg_joint_opt_report *rep, mg_error *err);

#endif
