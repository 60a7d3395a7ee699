/* Benchmark of the slice optimiser: the 2D square-peg and dovetail cases at r = 3.175 mm
 * (time per loss+gradient evaluation, time of a full 250-iteration run, violation areas
 * before/after), then whole joints: opt_bench [--gradient N] FILE.mxg... (wall time of
 * mg_joint_optimize per joint: the default flip method, or with --gradient the paper's
 * gradient method from MO with N iterations). */
#include "migumi/optimize.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void add_loop(mg_shape *s, const double *xy, size_t n)
{
    mg_loop l = {0};
    if (mg_loop_init(&l, n, NULL) != MG_OK)
        exit(1);
    for (size_t i = 0; i < n; i++) {
        l.v[i].x = xy[2 * i];
        l.v[i].y = xy[2 * i + 1];
    }
    if (mg_shape_add_loop(s, &l, NULL) != MG_OK)
        exit(1);
    mg_loop_free(&l);
}

static void build(mg_slice_problem *p, int which)
{
    memset(p, 0, sizeof *p);
    p->nparts = 2;
    p->parts = calloc(2, sizeof *p->parts);
    p->ncuts = 2;
    p->cuts = calloc(2, sizeof *p->cuts);
    p->weight = 1.0;
    double box[] = {-15, -15, 15, -15, 15, 15, -15, 15};
    for (size_t k = 0; k < 2; k++) {
        add_loop(&p->parts[k].fixed, box, 4);
        p->cuts[k].part = k;
        p->cuts[k].radius = 3.175;
    }
    if (which == 0) {
        double pocket[] = {-6, -6, 6, -6, 6, 6, -6, 6};
        double outer[] = {-20, -20, 20, -20, 20, 20, -20, 20};
        double hole[] = {-6, -6, -6, 6, 6, 6, 6, -6};
        add_loop(&p->cuts[0].design, pocket, 4);
        add_loop(&p->cuts[1].design, outer, 4);
        add_loop(&p->cuts[1].design, hole, 4);
    } else {
        double fa[] = {0, -20, 35, -20, 35, 20, 0, 20, 0, 5, -12, 8, -12, -8, 0, -5};
        double fb[] = {-35, -20, 0, -20, 0, -5, -12, -8, -12, 8, 0, 5, 0, 20, -35, 20};
        add_loop(&p->cuts[0].design, fa, 8);
        add_loop(&p->cuts[1].design, fb, 8);
    }
}

int main(int argc, char **argv)
{
    mg_opt_options o;
    mg_opt_options_default(&o);
    const char *names[2] = {"square peg", "dovetail"};
    for (int w = 0; w < 2; w++) {
        mg_slice_problem mo, p;
        build(&mo, w);
        build(&p, w);
        mg_opt_options full = o;
        full.r_start = 1.0;
        if (mg_slice_init_mo(&mo, &full, NULL) != MG_OK || mg_slice_init_mo(&p, &o, NULL) != MG_OK)
            return 1;
        double ov0, gp0, ov1, gp1;
        mg_slice_violation(&mo, 0.05, &ov0, &gp0, NULL);
        size_t n = mg_slice_nvars(&p);
        double *g = calloc(n + 1, sizeof *g);
        mg_slice_terms t;
        double t0 = now_s();
        int reps = 50;
        for (int k = 0; k < reps; k++)
            mg_slice_loss(&p, &o, NULL, MG_TERM_ALL, &t, g, NULL);
        double per = (now_s() - t0) / reps;
        mg_opt_report rep;
        t0 = now_s();
        if (mg_slice_optimize(&p, &o, &rep, NULL) != MG_OK)
            return 1;
        double topt = now_s() - t0;
        mg_slice_violation(&p, 0.05, &ov1, &gp1, NULL);
        printf("%-11s vars %3zu  loss+grad %.2f ms (S %zu P %zu occ %zu)  optimise %d it %.2f s  "
               "V_MO %.4f mm^2 -> V %.4f mm^2 (overlap %.4f gap %.4f, ratio %.4f)\n",
               names[w], n, 1e3 * per, t.n_surface, t.n_path, t.n_occ, rep.iterations, topt, ov0 + gp0, ov1 + gp1,
               ov1, gp1, (ov1 + gp1) / (ov0 + gp0));
        free(g);
        mg_slice_problem_free(&mo);
        mg_slice_problem_free(&p);
    }
    /* whole joints: opt_bench [--gradient N] FILE.mxg... -- wall time of mg_joint_optimize
     * per joint with the default method (flip), or the gradient method (init "mo", N
     * iterations) with --gradient */
    int gradient = 0;
    double total = 0.0, worst = 0.0;
    int nj = 0;
    for (int a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--gradient") && a + 1 < argc) {
            gradient = atoi(argv[++a]);
            continue;
        }
        mg_joint *j = NULL;
        mg_error err;
        if (mg_mxg_load(argv[a], NULL, 0, &j, &err) != MG_OK) {
            char line[2048];
            mg_error_format(&err, line, sizeof line);
            fprintf(stderr, "%s\n", line);
            return 1;
        }
        mg_opt_options oj;
        mg_opt_options_default(&oj);
        if (gradient > 0)
            oj.iterations = gradient;
        mg_joint *out = NULL;
        mg_joint_opt_report rep;
        double t0 = now_s();
        if (mg_joint_optimize(j, j->tool_radius, gradient > 0 ? MG_OPT_GRADIENT_MO : MG_OPT_FLIP, &oj, &out, &rep, &err) != MG_OK) {
            char line[2048];
            mg_error_format(&err, line, sizeof line);
            fprintf(stderr, "%s\n", line);
            mg_joint_free(j);
            return 1;
        }
        double dt = now_s() - t0;
        total += dt;
        worst = dt > worst ? dt : worst;
        nj++;
        size_t ncut = 0;
        for (size_t k = 0; k < j->nparts; k++)
            ncut += j->parts[k].ncuts;
        if (gradient > 0)
            printf("%-48s %zu parts %2zu cuts  gradient %d it  %7.2f s  slice V %.3f -> %.3f mm^3\n", argv[a],
                   j->nparts, ncut, gradient, dt, rep.overlap_before + rep.gap_before,
                   rep.overlap_after + rep.gap_after);
        else
            printf("%-48s %zu parts %2zu cuts  flip %d passes %2zu new cuts  %7.2f s\n", argv[a], j->nparts, ncut,
                   rep.flip_passes, rep.flip_new_cuts, dt);
        mg_joint_free(out);
        mg_joint_free(j);
    }
    if (nj)
        printf("%d joints: total %.2f s, mean %.2f s, worst %.2f s\n", nj, total, total / nj, worst);
    return 0;
}
