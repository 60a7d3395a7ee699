/* Internal to src/optimize: the evaluation context of one slice problem. */
#ifndef MG_OPT_SLICE_CTX_H
#define MG_OPT_SLICE_CTX_H

#include "optimize/opt_internal.h"

typedef struct occ_pt {
    mg_vec2 x;
    size_t part;
    double target; /* design occupancy O(x): 1 inside D_part */
} occ_pt;

typedef struct fb_pt {
    mg_vec2 y;
    double ds;
    size_t part;
} fb_pt;

/* Witness of a part SDF: the fixed region (comp = -1) or cut comp's path. */
typedef struct pwit {
    size_t part;
    long comp;
    owit w;
} pwit;

typedef struct sctx {
    const mg_slice_problem *p;
    mg_opt_options o;
    double weight;
    double rmax, spacing, cell, alpha, omega, contact, tol;
    double *rad;        /* current radius per cut */
    size_t *lfirst;     /* per cut: index of its first loop in lbase */
    long *lbase;        /* per loop: index of its first variable, -1 if frozen */
    size_t nvars;
    occ_pt *occ;
    size_t nocc;
    fb_pt *fb;
    size_t nfb;
    double *grad;       /* during an evaluation */
    mg_slice_terms t;
} sctx;

mg_status sctx_init(sctx *c, const mg_slice_problem *p, const mg_opt_options *o, mg_error *err);
void sctx_free(sctx *c);
mg_status sctx_layout(sctx *c); /* recompute lfirst, lbase, nvars from c->p's paths */
void sctx_eval(sctx *c, unsigned terms, double *grad);
double sctx_design_sdf(const sctx *c, size_t b, mg_vec2 x);
double sctx_part_sdf(const sctx *c, size_t b, mg_vec2 x, pwit *pw);
dn sctx_part_sdf_dual(const sctx *c, const pwit *pw, dn x, dn y, long slotvar[MG_DN]);
void sctx_dseg(const sctx *c, const mg_shape *s, long cut, size_t loop, size_t seg, int slot0, dseg *out,
               long slotvar[MG_DN]);

#endif
