/* Benchmark: time and triangle count to mesh a 2-part joint at default and fine
 * settings, with an estimate of the mesh-to-surface error.
 * usage: mesh_bench [FILE.mxg] [RADIUS]   (default: joints/koshikake-ari-tsugi.mxg, 3.175)
 * The error is max |distance bound| over 7 points per triangle (vertices, edge midpoints,
 * centroid): every vertex is on the exact surface by construction, so this measures the
 * chord error of the facets. */
#include "migumi/solid.h"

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

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double mesh_error(const mg_eval_part *p, const mg_mesh *m, double *p999)
{
    double worst = 0;
    size_t n7 = 7 * m->nt, over = 0;
    long nt = (long)m->nt;
#pragma omp parallel for reduction(max : worst) schedule(static)
    for (long t = 0; t < nt; t++) {
        const double *A = m->v + 3 * m->t[3 * t], *B = m->v + 3 * m->t[3 * t + 1], *C = m->v + 3 * m->t[3 * t + 2];
        const double w[7][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5, 0.5, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5},
                                {1.0 / 3, 1.0 / 3, 1.0 / 3}};
        for (int k = 0; k < 7; k++) {
            mg_vec3 q = {w[k][0] * A[0] + w[k][1] * B[0] + w[k][2] * C[0], w[k][0] * A[1] + w[k][1] * B[1] + w[k][2] * C[1],
                         w[k][0] * A[2] + w[k][1] * B[2] + w[k][2] * C[2]};
            double d = fabs(mg_eval_part_sdf(p, q, NULL));
            if (d > worst)
                worst = d;
        }
    }
    /* the 99.9th percentile by bisection on a count */
    double lo = 0, hi = worst;
    for (int it = 0; it < 30 && n7 > 0; it++) {
        double mid = 0.5 * (lo + hi);
        over = 0;
        for (size_t t = 0; t < m->nt; t++) {
            const double *A = m->v + 3 * m->t[3 * t], *B = m->v + 3 * m->t[3 * t + 1], *C = m->v + 3 * m->t[3 * t + 2];
            mg_vec3 q = {(A[0] + B[0] + C[0]) / 3, (A[1] + B[1] + C[1]) / 3, (A[2] + B[2] + C[2]) / 3};
            if (fabs(mg_eval_part_sdf(p, q, NULL)) > mid)
                over++;
        }
        if ((double)over > 0.001 * (double)m->nt)
            lo = mid;
        else
            hi = mid;
    }
    *p999 = hi;
    return worst;
}

static const char PEG[] =
    "part base {\n  stock box(min = [0, 0, 0], max = [40, 40, 20])\n"
    "  cut pocket {\n    plane origin [20, 20, 20] normal [0, 0, 1]\n    depth 10\n    profile rect([16, 16])\n  }\n}\n"
    "part peg {\n  stock box(min = [12, 12, 10], max = [28, 28, 40])\n}\n";

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : "joints/koshikake-ari-tsugi.mxg";
    double r = argc > 2 ? atof(argv[2]) : 3.175;
    mg_joint *j = NULL;
    mg_error err;
    if (mg_mxg_load(path, NULL, 0, &j, &err) != MG_OK) {
        fprintf(stderr, "mesh_bench: %s (%s); using a built-in peg joint\n", path, err.msg);
        path = "built-in peg";
        if (mg_mxg_parse(PEG, sizeof PEG - 1, "peg", NULL, 0, &j, &err) != MG_OK)
            return 1;
    }
    mg_eval *s = NULL;
    if (mg_eval_new(j, r, MG_CUTS_OPENED, 0, &s, &err) != MG_OK) {
        fprintf(stderr, "mesh_bench: %s\n", err.msg);
        return 1;
    }
    const struct { const char *name; mg_mesh_opts o; } settings[] = {
        {"default (tolerance 0.01 mm)", {0}},
        {"coarse (tolerance 0.05 mm)", {.tolerance = 0.05}},
        {"fine (tol 0.002, max 400 cells)", {.tolerance = 0.002}},
    };
    printf("joint %s, r = %g mm, %zu parts\n", path, r, s->nparts);
    for (size_t k = 0; k < sizeof settings / sizeof settings[0]; k++) {
        /* warm-up run, then the best of 3 */
        double best = INFINITY, bestcpu = INFINITY, p999 = 0;
        size_t tris = 0;
        double err_max = 0, cell = 0, vol = 0;
        bool ok = true;
        for (int rep = 0; rep < 4; rep++) {
            double t0 = now_s(), c0 = cpu_s();
            mg_mesh m[16];
            size_t np = s->nparts < 16 ? s->nparts : 16;
            for (size_t p = 0; p < np; p++) {
                mg_mesh_stats st;
                if (mg_eval_part_mesh(&s->parts[p], &settings[k].o, &m[p], &st, &err) != MG_OK) {
                    fprintf(stderr, "mesh_bench: %s\n", err.msg);
                    return 1;
                }
                cell = p == 0 ? st.cell : fmin(cell, st.cell);
            }
            double t1 = now_s(), c1 = cpu_s();
            if (rep > 0 && t1 - t0 < best)
                best = t1 - t0;
            if (rep > 0 && c1 - c0 < bestcpu)
                bestcpu = c1 - c0;
            tris = 0;
            vol = 0;
            for (size_t p = 0; p < np; p++) {
                tris += m[p].nt;
                if (rep == 3) {
                    mg_mesh_check ck;
                    mg_mesh_validate(&m[p], &ck);
                    ok &= ck.ok;
                    vol += ck.volume;
                    double q999 = 0;
                    double e = mesh_error(&s->parts[p], &m[p], &q999);
                    if (e > err_max)
                        err_max = e;
                    if (q999 > p999)
                        p999 = q999;
                }
                mg_mesh_free(&m[p]);
            }
        }
        printf("%-34s min cell %.3f mm %7zu triangles  wall %6.3f s  cpu %6.3f s  facet error max %.4f / p99.9 %.4f mm  volume %.1f mm^3  %s\n",
               settings[k].name, cell, tris, best, bestcpu, err_max, p999, vol, ok ? "closed" : "NOT CLOSED");
    }
    mg_eval_free(s);
    mg_joint_free(j);
    return 0;
}
