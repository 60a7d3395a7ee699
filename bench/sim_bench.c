/* Benchmark: cutting simulation time per part and joint, and per million dexel-moves.
 *
 * usage: sim_bench [--resolution H] [--threads N]
 *            a synthetic joint: two 30 x 30 x 70 mm parts, each milled in three setups
 *            (+Z pocket, +X slot, a 45-degree pocket) with 1.5 mm step-downs, 40 %
 *            step-over offset loops and helical entries, as CAM writes them
 *        sim_bench [--resolution H] [--threads N] [--exact] JOINT.mxg GCODE...
 *            real programs (e.g. migumi cam's): migumi simulate's work, timed per part,
 *            against the model as migumi simulate builds it (opened at r, air free; with
 *            --exact the profiles as written, for optimised joints)
 * Prints one line per part and a total; times are wall-clock (and CPU) seconds. */
#include "migumi/eval.h"
#include "migumi/gcode.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define R 3.175

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- synthetic programs ---- */

/* A rectangular pocket [x0, x1] x [y0, y1] (machine, tool-centre region grown by r),
 * depth d below z = 0: per level a helical entry at the centre, then offset rectangles
 * from the inside out, 0.4 D apart, the last one on the wall. */
static void pocket(mg_buf *b, double x0, double y0, double x1, double y1, double d)
{
    double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), step = 0.8 * R, dz = 1.5;
    double hx = 0.5 * (x1 - x0) - R, hy = 0.5 * (y1 - y0) - R;
    mg_buf_printf(b, "G0 Z5\nG0 X%.4f Y%.4f\nG0 Z0.5\n", cx + 1, cy);
    for (double z = -dz; z > -d - dz + 1e-9; z -= dz) {
        if (z < -d)
            z = -d;
        mg_buf_printf(b, "G3 X%.4f Y%.4f Z%.4f I-1 J0 F400\n", cx + 1, cy, z);
        int n = (int)ceil(fmax(hx, hy) / step);
        for (int k = 1; k <= n; k++) {
            double ox = hx * k / n, oy = hy * k / n;
            mg_buf_printf(b, "G1 X%.4f Y%.4f F1500\n", cx + ox, cy - oy);
            mg_buf_printf(b, "G1 Y%.4f\nG1 X%.4f\nG1 Y%.4f\nG1 X%.4f\n", cy + oy, cx - ox, cy - oy, cx + ox);
        }
        mg_buf_printf(b, "G1 X%.4f Y%.4f\n", cx + 1, cy);
    }
    mg_buf_printf(b, "G0 Z5\n");
}

static mg_gcode *program(const char *setup, double x0, double y0, double x1, double y1, double d)
{
    mg_buf b = {0};
    mg_buf_printf(&b, "(migumi-setup part=p %s)\nG21 G90 G17 G91.1\nS18000 M3\nG0 Z10\nG0 X0 Y0\n", setup);
    pocket(&b, x0, y0, x1, y1, d);
    mg_buf_printf(&b, "M5\nM30\n");
    mg_gcode *g = NULL;
    mg_error err;
    if (b.failed || mg_gcode_parse(b.data, b.len, "synthetic.nc", NULL, &g, NULL, &err) != MG_OK) {
        fprintf(stderr, "sim_bench: synthetic program: %s\n", b.failed ? "out of memory" : err.msg);
        exit(1);
    }
    mg_buf_free(&b);
    return g;
}

static mg_status box_fn(void *ctx, mg_vec3 p0, mg_vec3 d, double t0, double t1, mg_ivals *out, mg_error *err)
{
    const double *bx = ctx;
    (void)p0;
    int k = d.x != 0 ? 0 : d.y != 0 ? 1 : 2;
    return mg_ivals_push(out, fmax(t0, bx[k]), fmin(t1, bx[3 + k]), err);
}

static int synthetic(const mg_sim_opts *o)
{
    /* Part frame: 30 x 70 x 30 box; setups: top face (+Z), end face (+X), and the
     * 45-degree face between +Y and +Z. */
    static const double bx[6] = {-15, 0, -15, 15, 70, 15};
    const char *setups[3] = {"origin=0,0,15 u=1,0,0 v=0,1,0 n=0,0,1",
                             "origin=15,0,0 u=0,1,0 v=0,0,1 n=1,0,0",
                             "origin=0,60,15 u=1,0,0 v=0,0.70710678118654752,-0.70710678118654752"};
    mg_gcode *g[3] = {program(setups[0], -10, 5, 10, 19, 10), program(setups[1], 20, -5, 50, 5, 8),
                      program(setups[2], -6, -6, 6, 6, 6)};
    double total = 0, total_cpu = 0;
    size_t pairs = 0;
    for (int part = 0; part < 2; part++) {
        double t0 = now_s(), c0 = cpu_s();
        mg_sim *s = NULL;
        mg_error err;
        if (mg_sim_new((mg_vec3){bx[0], bx[1], bx[2]}, (mg_vec3){bx[3], bx[4], bx[5]}, o, box_fn, (void *)bx, &s,
                       &err) != MG_OK) {
            fprintf(stderr, "sim_bench: %s\n", err.msg);
            return 1;
        }
        mg_sim_report rep;
        memset(&rep, 0, sizeof rep);
        for (int k = 0; k < 3; k++) {
            mg_gc_setup su = g[k]->setup;
            if (mg_sim_run(s, g[k], &su, &rep, &err) != MG_OK) {
                fprintf(stderr, "sim_bench: %s\n", err.msg);
                return 1;
            }
        }
        double v = mg_sim_volume(s), t = now_s() - t0, c = cpu_s() - c0;
        printf("part %d: %zu moves (%zu arcs), %zu dexel-moves, removed %.1f mm^3: %.3f s (cpu %.3f s), "
               "%.3f s per million dexel-moves\n", part, rep.moves, rep.arcs, rep.dexel_moves,
               mg_sim_stock_volume(s) - v, t, c, t / (1e-6 * (double)rep.dexel_moves));
        total += t;
        total_cpu += c;
        pairs += rep.dexel_moves;
        mg_sim_free(s);
    }
    printf("joint (2 parts, 6 programs) at %.3g mm, %d threads: %.3f s (cpu %.3f s), %.3f s per million "
           "dexel-moves\n", o->resolution, omp_get_max_threads(), total, total_cpu, total / (1e-6 * (double)pairs));
    for (int k = 0; k < 3; k++)
        mg_gcode_free(g[k]);
    return 0;
}

/* ---- real programs ---- */

static int real(const mg_sim_opts *o0, bool exact, const char *joint, char **files, int n)
{
    mg_joint *j = NULL;
    mg_eval *ev = NULL;
    mg_error err;
    /* The model as `migumi simulate` builds it: opened at r with the air free, or with
     * --exact (optimised joints) the profiles as written. */
    mg_eval_opts eo = mg_eval_opts_default();
    eo.mode = exact ? MG_CUTS_AS_WRITTEN : MG_CUTS_OPENED;
    eo.air_free = !exact;
    if (mg_mxg_load(joint, NULL, 0, &j, &err) != MG_OK || mg_eval_build(j, &eo, &ev, &err) != MG_OK) {
        fprintf(stderr, "sim_bench: %s: %s\n", joint, err.msg);
        return 1;
    }
    mg_gcode **g = calloc((size_t)n, sizeof *g);
    mg_gc_setup *su = calloc((size_t)n, sizeof *su);
    long *part = calloc((size_t)n, sizeof *part);
    for (int i = 0; i < n; i++) {
        if (mg_gcode_load(files[i], NULL, &g[i], NULL, &err) != MG_OK) {
            fprintf(stderr, "sim_bench: %s:%d:%d: %s\n", files[i], err.line, err.col, err.msg);
            return 1;
        }
        su[i] = g[i]->setup;
        part[i] = g[i]->setup.part[0] ? mg_joint_find_part(j, g[i]->setup.part) : 0;
        if (part[i] < 0) {
            fprintf(stderr, "sim_bench: %s: no part %s\n", files[i], g[i]->setup.part);
            return 1;
        }
    }
    double total = 0, total_cpu = 0;
    size_t pairs = 0;
    for (size_t p = 0; p < j->nparts; p++) {
        mg_gcode *pg[256];
        mg_gc_setup ps[256];
        size_t m = 0;
        for (int i = 0; i < n && m < 256; i++)
            if (part[i] == (long)p) {
                pg[m] = g[i];
                ps[m++] = su[i];
            }
        if (!m)
            continue;
        mg_sim_opts o = *o0;
        o.tool_radius = ev->radius;
        mg_sim_verdict v;
        double t0 = now_s(), c0 = cpu_s();
        if (mg_simulate_part(&ev->parts[p], NULL, pg, ps, m, &o, &v, NULL, NULL, &err) != MG_OK) {
            fprintf(stderr, "sim_bench: %s\n", err.msg);
            return 1;
        }
        double t = now_s() - t0, cpu = cpu_s() - c0;
        printf("part %s: %zu programs, %zu moves, %zu dexel-moves: %.3f s (cpu %.3f s), max gouge %.4f, "
               "leftover %.4f mm, volume %+.4f%%\n", j->parts[p].name, m, v.rep.moves, v.rep.dexel_moves, t,
               cpu, v.cmp.max_gouge, v.cmp.max_leftover, 100 * v.volume_error);
        total += t;
        total_cpu += cpu;
        pairs += v.rep.dexel_moves;
    }
    printf("joint %s at %.3g mm, %d threads: %.3f s (cpu %.3f s), %zu dexel-moves, cpu %.3f s per million "
           "dexel-moves\n", joint, o0->resolution, omp_get_max_threads(), total, total_cpu, pairs,
           total_cpu / (1e-6 * (double)(pairs ? pairs : 1)));
    for (int i = 0; i < n; i++)
        mg_gcode_free(g[i]);
    free(g);
    free(su);
    free(part);
    mg_eval_free(ev);
    mg_joint_free(j);
    return 0;
}

int main(int argc, char **argv)
{
    mg_sim_opts o = mg_sim_opts_default();
    o.tool_radius = R;
    bool exact = false;
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        if (!strcmp(argv[i], "--resolution") && i + 1 < argc)
            o.resolution = atof(argv[++i]);
        else if (!strcmp(argv[i], "--threads") && i + 1 < argc)
            omp_set_num_threads(atoi(argv[++i]));
        else if (!strcmp(argv[i], "--exact"))
            exact = true;
        else {
            fprintf(stderr, "usage: sim_bench [--resolution H] [--threads N] [--exact] [JOINT.mxg GCODE...]\n");
            return 2;
        }
    }
    if (i < argc)
        return argc - i < 2 ? 2 : real(&o, exact, argv[i], argv + i + 1, argc - i - 1);
    return synthetic(&o);
}
