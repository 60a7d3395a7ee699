/* migumi analysis — millability and coupling of a joint at a bit radius, and the
 * baselines MO, ODF, dogbone and T-bone (issue #5). See docs/analysis.md.
 *
 * Evaluation semantics. A part is its stock minus its cuts; a cut removes the prism
 * { origin + x u + y v + z n : (x, y) in S, z >= -depth } where S, the region the cut
 * "actually removes", is
 *   - open(eval(profile), r_c) by default (the MXG_r semantics, r_c = the cut's radius
 *     in force, mg_cut_radius), which is millable by construction;
 *   - eval(profile) itself with MG_CUTS_AS_WRITTEN: the profile must be milled as written.
 *     Baseline outputs (ODF's flipped cuts, dogbone unions) are evaluated this way and
 *     their millability is what the test decides.
 * With radius 0 both coincide: the design (MXG_0).
 *
 * All volumes are in mm^3, lengths in mm, points in world coordinates of the state
 * analysed (millability points: the assembled frame). */
#ifndef MIGUMI_ANALYSIS_H
#define MIGUMI_ANALYSIS_H

#include "migumi/common.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"
#include "migumi/eval.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MG_MILL_EPS_DEFAULT 0.01   /* mm: Hausdorff threshold of the Minkowski test */
#define MG_TAU_DEFAULT 135.0       /* mm^3: coupled when violation < tau */
#define MG_VOXELS_DEFAULT 256      /* cells across the smallest extent of the joint */
#define MG_VOXEL_SAMPLES_DEFAULT 2 /* k: k^3 stratified sample points per voxel */

/* ---- millability (Proposition 1.1) ---- */
typedef struct mg_cut_mill {
    size_t part, cut;
    bool millable;        /* max_deviation <= eps (nesting/access hold by construction) */
    bool nesting;         /* height field from the tool side: true for every MXG cut */
    double max_deviation; /* mm: Hausdorff distance of the removed region to its opening */
    mg_vec3 where;        /* world (assembled) point of the worst deviation */
    double radius;        /* tool radius tested */
} mg_cut_mill;

typedef struct mg_mill_report {
    mg_cut_mill *cuts;
    size_t ncuts;
    bool millable;        /* every cut millable */
    double eps;
} mg_mill_report;

/* Test every cut of the evaluated joint `a` against a bit of radius `radius` (NAN: the
 * radius of each cut in force). eps <= 0: MG_MILL_EPS_DEFAULT. */
mg_status mg_millability(const mg_eval *a, double radius, double eps, mg_mill_report *out,
                         mg_error *err);
void mg_mill_report_free(mg_mill_report *r);

/* ---- coupling ---- */
typedef struct mg_pair_metrics {
    size_t a, b;
    bool mating;              /* the design parts share an interface in this state */
    double overlap, gap;      /* slice-wise exact, mm^3 */
    double voxel_overlap, voxel_gap;
    mg_vec3 omega_lo, omega_hi; /* coupling box of the pair (empty: lo > hi) */
} mg_pair_metrics;

typedef struct mg_coupling_opts {
    double tau;        /* <= 0: MG_TAU_DEFAULT */
    int voxels;        /* <= 0: MG_VOXELS_DEFAULT */
    double margin;     /* Omega dilation in mm (0 allowed); NAN: 2 r + one voxel */
    int axis;          /* slice axis 1/2/3 = x/y/z; 0: chosen from the cut normals */
    int gauss;         /* Gauss-Legendre points per interval; <= 0: 5 */
    double max_step;   /* mm, longest integration interval; <= 0: extent / 32 */
    double flatten_tol;/* mm, chord error of arcs flattened in oblique sections; <= 0: 1e-3 */
    bool skip_exact;   /* voxel metrics only */
    int voxel_samples; /* k: every voxel is sampled at k^3 points (k^2 grid lines across it
                        * on a multi-jittered pattern, k points along each, staggered), so
                        * that it counts with its occupied fraction; 1 = the paper's
                        * cell-centre protocol; <= 0: MG_VOXEL_SAMPLES_DEFAULT; at most 8 */
} mg_coupling_opts;
/* tau MG_TAU_DEFAULT, voxels MG_VOXELS_DEFAULT, margin NAN (automatic), axis 0 (chosen),
 * gauss 5, max_step 0 (extent / 32), flatten_tol MG_EVAL_FLATTEN_TOL, voxel_samples
 * MG_VOXEL_SAMPLES_DEFAULT. Zero-initialised fields other than margin also mean their
 * default. */
mg_coupling_opts mg_coupling_opts_default(void);

typedef struct mg_coupling {
    mg_pair_metrics *pairs;
    size_t npairs;
    double overlap, gap, violation, deviation;             /* slice-wise exact */
    double voxel_overlap, voxel_gap, voxel_violation, voxel_deviation;
    double violation_area;    /* mm^2: lateral boundary area of the overlap and gap
                               * regions (slice perimeters integrated); the voxel counts can
                               * differ from the exact volumes by up to cell / 2 times it
                               * with cell centres (voxel_samples 1), about cell / (2 k^2)
                               * times it with k^3 samples */
    double tau;
    bool coupled;             /* violation < tau (slice-wise; voxel when skip_exact) */
    double voxel_cell;        /* mm */
    int grid[3];
    int voxel_samples;        /* k used: k^3 sample points per voxel (1: cell centres) */
    int axis;                 /* slice axis used (0/1/2 = x/y/z; -1: none) */
    size_t slices;            /* sections evaluated */
    mg_vec3 omega_lo, omega_hi; /* bounding box of Omega */
} mg_coupling;

/* Coupling metrics of the evaluated joint `a` against the design `design` (the same
 * joint's parts at r = 0 in the same state: built with mg_eval_new(j, 0, MG_CUTS_DESIGN, key, ...)).
 * Both must have the same parts. */
mg_status mg_coupling_compute(const mg_eval *a, const mg_eval *design,
                              const mg_coupling_opts *opt, mg_coupling *out, mg_error *err);
void mg_coupling_free(mg_coupling *c);

/* A method's model (a baseline, an optimised joint) evaluated with its cuts milled as
 * written (MG_CUTS_AS_WRITTEN) at radius r against the design (mg_eval_new(j, 0, MG_CUTS_DESIGN,
 * 0, ...)): millability (when mill) and the coupling metrics with the options co (NULL:
 * defaults). */
typedef struct mg_model_eval {
    bool millable, coupled;
    double overlap, gap, violation, deviation; /* slice-wise exact, mm^3 */
} mg_model_eval;
mg_status mg_evaluate_model(const mg_joint *model, const mg_eval *design, double r,
                            const mg_coupling_opts *co, bool mill, mg_model_eval *out, mg_error *err);

/* ---- baselines ---- */
typedef enum mg_method {
    MG_METHOD_DESIGN = 0, /* the file as written (MXG_r semantics) */
    MG_METHOD_MO,         /* every profile -> OPEN(profile, r) */
    MG_METHOD_ODF,        /* MO, then residuals flipped into the mating parts */
    MG_METHOD_DOGBONE,    /* disks on the bisector of every rounded convex corner */
    MG_METHOD_TBONE       /* disks pushed along the longer adjacent edge */
} mg_method;
const char *mg_method_name(mg_method m);
bool mg_method_parse(const char *s, mg_method *out);

/* Build the baseline joint model of `j` (taken as the MXG_0 design) at radius r (NAN:
 * the joint's tool radius; per-cut overrides apply). The result is a new joint whose
 * cuts are to be evaluated with MG_CUTS_AS_WRITTEN and whose tool radius is r (when given);
 * MG_METHOD_DESIGN returns a copy. */
mg_status mg_baseline(const mg_joint *j, mg_method m, double radius, mg_joint **out,
                      mg_error *err);
/* A deep copy of a joint. */
mg_joint *mg_joint_clone(const mg_joint *j);

#ifdef __cplusplus
}
#endif
#endif
