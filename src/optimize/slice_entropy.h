/* Internal to src/optimize: the entropy down-weighting of ambiguous L_P samples in
 * slices with three or more parts (supplement §2.4, paper-notes §4.7; docs/optimize.md
 * "Entropy weighting"). Implemented in slice_loss.c.
 *
 * For a mill-path sample x of cut i (part a), every other part b that has a mill path
 * in the slice gives one candidate distance d_b = min over b's cuts j of |sdf_gj(x)|
 * (unsigned: the distance to the nearest opposing point on b's path curves). The k smallest (ties: lower part
 * index first) form p_m = softmax(-d_m / T); H = -sum p_m ln p_m / ln k_eff with
 * k_eff = the number of candidates taken. The sample's L_P contribution is multiplied by
 *     w = 1 - smoothstep((H - threshold) / ramp)      (smoothstep(u) = 3u^2 - 2u^3, u in [0, 1])
 * so w = 1 for H <= threshold and w = 0 for H >= threshold + ramp. With k_eff < 2 (a
 * single opposing part: every 2-part slice) there is no weighting at all and the L_P
 * contribution is bit-identical to the unweighted one. w is a smooth function of the
 * variables and is differentiated exactly (the loss is w * ds * e^2).
 * Defaults (sctx_entropy_params): k = 2, T = r_max, threshold 0.5, ramp 0.4. */
#ifndef MG_OPT_SLICE_ENTROPY_H
#define MG_OPT_SLICE_ENTROPY_H

#include "optimize/slice_ctx.h"

#define OPT_ENTROPY_KMAX 8

typedef struct opt_entropy {
    int k;            /* candidates (opposing parts) taken, 2..OPT_ENTROPY_KMAX; < 2: off */
    double temp;      /* softmax temperature T (mm); <= 0: off */
    double threshold; /* normalised entropy where the down-weighting starts; >= 1: off */
    double ramp;      /* width of the smooth ramp from w = 1 to w = 0 (> 0) */
} opt_entropy;

/* The parameters sctx_eval uses for this context (from its options / the defaults). */
void sctx_entropy_params(const sctx *c, opt_entropy *e);

/* sctx_eval with explicit entropy parameters (NULL: no weighting). */
void sctx_eval_entropy(sctx *c, unsigned terms, double *grad, const opt_entropy *e);

/* The L_P weight w of a mill-path point x of cut `cut` (1 where no weighting applies);
 * if entropy != NULL it receives the normalised entropy H (0 where k_eff < 2) and if
 * kused != NULL the number of candidates k_eff. */
double sctx_path_weight(const sctx *c, const opt_entropy *e, size_t cut, mg_vec2 x, double *entropy,
                        size_t *kused);

#endif
