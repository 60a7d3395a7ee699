/* The optimiser on the dataset, shared by test_optimize_dataset (one bit, all 30 joints)
 * and test_optimize_dataset_bits (a second bit, on the joints that need it): one joint's
 * run with the assembly check, the evaluation against its design and the setup figures.
 * Two CTest tests, not one, so that `ctest -j` runs the two sweeps side by side. */
#ifndef MG_OPTDATASET_H
#define MG_OPTDATASET_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/analysis.h"
#include "migumi/optimize.h"

/* The joints that do not fit with one bit (r = 3.175), each for its reason
 * (docs/optimize.md, "Fits"; docs/benchmarks.md): test_optimize_dataset asserts that every
 * other joint fits with one bit, test_optimize_dataset_bits that these fit with a second
 * bit of r / 2. NEED_SMALL_N first: the ones the small bit is known to be needed for
 * (asserted both ways):
 * - uwaba-tome-toshi-hozo-tsugi: 6 mm slots against a 6.35 mm bit;
 * - ken-tome-hozo-tsugi: the mortise's four vertical fillets face the tenon, which only
 *   the post's end grain could round; four small-bit dogbones (131 mm^3 of gap) fit
 *   within tau, the 3.175 ones (483 mm^3) do not (the relief's gap budget of 0.99 tau);
 * - daimochi-tsugi: the fillets where the lower's lap floor meets the stub tenon's face
 *   (and the upper's, mirrored) sit in the other member's edge; the relief pass must
 *   spend its gap budget on the cheapest disks first, whichever cut they are on.
 * Then: kakushi-arigata-kumi-tsugi (10.9 mm^3 of overlap left for 133 of gap) and
 * kanawa-tsugi (its key is rounded only from its end grain; dogbones ~345 mm^3). The finger
 * joint fits with one bit since a new setup's window takes the whole band of overlap it
 * reaches (flip.c, window_extend; docs/optimize.md, "Fits"); suberi-hozo-sashi (relief pass)
 * since a mill path whose dilation the 2D kernel gets wrong is written without its
 * sub-micrometre steps (flip.c, final_path: its komisen lost 553 mm^3 to a lost hole). */
#define NEED_SMALL_N 3
static const char *const not_one_bit[] = {"uwaba-tome-toshi-hozo-tsugi.mxg", "ken-tome-hozo-tsugi.mxg",
                                          "daimochi-tsugi.mxg",              "kakushi-arigata-kumi-tsugi.mxg",
                                          "kanawa-tsugi.mxg"};
#define NOT_ONE_BIT_N (sizeof not_one_bit / sizeof not_one_bit[0])

/* index in not_one_bit of the joint file path, or -1 */
static inline int not_one_bit_index(const char *path)
{
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    for (size_t q = 0; q < NOT_ONE_BIT_N; q++)
        if (strcmp(base, not_one_bit[q]) == 0)
            return (int)q;
    return -1;
}

typedef struct result {
    int ok;              /* 1: evaluated; 0: error (msg) */
    char msg[512];
    bool millable, coupled, odf_coupled;
    double V, gap, odf_V;
    bool assembles, fits, rep_fits, relief;
    double asm_overlap;
    int end_grain_gained;   /* setups facing end grain in the output beyond the design's */
    double plane_offset;    /* new cuts: plane to stock face (mm) */
    size_t setups_before, setups_after;
    size_t bit_changes, on_small; /* the report's bit changes; cuts on a bit below r */
} result;

/* setups (distinct cut directions of a part) facing their stock's end grain, on the
 * parts whose file does not allow it (`allow end_grain`: the finger joint's) */
static inline int end_grain_setups(const mg_joint *j)
{
    int n = 0;
    for (size_t k = 0; k < j->nparts; k++) {
        const mg_part *p = &j->parts[k];
        if (p->allow_end_grain)
            continue;
        for (size_t c = 0; c < p->ncuts; c++) {
            bool seen = false;
            for (size_t q = 0; q < c && !seen; q++) {
                mg_vec3 a = p->cuts[q].frame.n, b = p->cuts[c].frame.n;
                seen = a.x * b.x + a.y * b.y + a.z * b.z > 1.0 - 1e-6;
            }
            n += !seen && mg_stock_end_grain(&p->stock, p->cuts[c].frame.n);
        }
    }
    return n;
}

/* largest |distance| between a new cut's plane and its stock's face along the normal
 * (the stock's top in the cut frame): new cuts sit on the face the bit enters from */
static inline double new_plane_offset(const mg_joint *j, const mg_joint *out)
{
    double worst = 0.0;
    for (size_t k = 0; k < out->nparts && k < j->nparts; k++)
        for (size_t c = j->parts[k].ncuts; c < out->parts[k].ncuts; c++) {
            double top, bot;
            mg_stock_extent(&out->parts[k].stock, &out->parts[k].cuts[c].frame, &top, &bot);
            if (fabs(top) > worst)
                worst = fabs(top);
        }
    return worst;
}

static inline size_t setups(const mg_joint *j)
{
    size_t n = 0;
    for (size_t k = 0; k < j->nparts; k++)
        n += mg_part_setups(&j->parts[k]);
    return n;
}

/* with_odf: also the ODF baseline's V (the one-bit sweep compares against it) */
static inline void run_joint(const char *path, double r, const mg_opt_options *o, bool with_odf, result *res)
{
    mg_error err;
    mg_error_clear(&err);
    mg_joint *j = NULL, *out = NULL, *odf = NULL;
    mg_eval *design = NULL;
    mg_coupling_opts co = mg_coupling_opts_default(); co.voxels = 16; /* the voxel figures are not used here */
    mg_model_eval us = {0}, them = {0};
    mg_joint_opt_report rep = {0};
    mg_assembly_report as = {0};
    res->ok = mg_mxg_load(path, NULL, 0, &j, &err) == MG_OK && mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err) == MG_OK &&
              mg_joint_optimize(j, r, MG_OPT_FLIP, o, &out, &rep, &err) == MG_OK &&
              mg_assembly_check(out, NULL, &as, &err) == MG_OK &&
              mg_evaluate_model(out, design, r, &co, true, &us, &err) == MG_OK &&
              (!with_odf || (mg_baseline(j, MG_METHOD_ODF, r, &odf, &err) == MG_OK &&
                             mg_evaluate_model(odf, design, r, &co, false, &them, &err) == MG_OK));
    res->millable = us.millable;
    res->coupled = us.coupled;
    res->V = us.violation;
    res->gap = us.gap;
    res->odf_coupled = them.coupled;
    res->odf_V = them.violation;
    res->assembles = as.ok;
    res->asm_overlap = as.collision ? as.overlap : as.max_overlap;
    res->fits = as.ok && us.coupled;
    res->rep_fits = rep.fits;
    res->relief = rep.relief;
    res->bit_changes = rep.bit_changes;
    res->on_small = 0;
    if (res->ok) {
        for (size_t k = 0; k < out->nparts; k++)
            for (size_t c = 0; c < out->parts[k].ncuts; c++)
                res->on_small += mg_cut_radius(out, &out->parts[k].cuts[c], r) < r;
        res->end_grain_gained = end_grain_setups(out) - end_grain_setups(j);
        res->plane_offset = new_plane_offset(j, out);
        res->setups_before = setups(j);
        res->setups_after = setups(out);
    }
    if (!res->ok)
        mg_error_format(&err, res->msg, sizeof res->msg);
    mg_joint_free(odf);
    mg_joint_free(out);
    mg_eval_free(design);
    mg_joint_free(j);
}


#endif
