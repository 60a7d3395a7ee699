/* Benchmark: time and triangle count to mesh a 2-part joint at default and fine
 * settings, with an estimate of the mesh-to-surface error.
 * usage: mesh_bench [FILE.mxg] [RADIUS]   (default: joints/koshikake-ari-tsugi.mxg, 3.175)
 *        mesh_bench --all JOINTS_DIR [OPT_DIR]
 *   every joint at r = 0 and 3.175 (opened cuts) and, with OPT_DIR holding the output of
 *   `migumi optimize J -r 3.175 -o OPT_DIR/<name>.mxg`, optimised (cuts as written): per
 *   part the mesher used (layers, faces or grid), triangles, CPU time, closedness, mesh vs
 *   exact volume and mesh vs model components (mg_eval_part_components, sections at most
 *   0.5 mm apart); parts of equal exact volume (mirror copies) compared with each other.
 *        mesh_bench --scad FILE.mxg RADIUS TOL OUTDIR
 *   writes OUTDIR/<part>.scad: the same parts as OpenSCAD CSG (stock minus the opened cut
 *   profiles linearly extruded, arcs flattened to chord error TOL) for comparing with
 *   `openscad -o part.stl part.scad`; prints this mesher's triangles and CPU time per part
 *   at tolerance TOL / 0.6 (the same chord sagitta TOL: migumi's arcs have sagitta 0.6 T).
 * The error is max |distance bound| over 7 points per triangle (vertices, edge midpoints,
 * centroid): every vertex is on the exact surface by construction, so this measures the
 * chord error of the facets. */
#include "migumi/solid.h"

#include <dirent.h>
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

typedef struct sweep { size_t parts, closed, layers, tris, comp_ok, pairs; double worst, secs, pair_worst; } sweep;

static void sweep_joint(const char *path, const char *label, double r, mg_cut_mode mode, sweep *sw)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_eval *e = NULL;
    if (mg_mxg_load(path, NULL, 0, &j, &err) != MG_OK || mg_eval_new(j, r, mode, 0, &e, &err) != MG_OK) {
        printf("%-40s %-6s  error: %s\n", path, label, err.msg);
        mg_joint_free(j);
        return;
    }
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    double vm[64], vx[64];
    for (size_t i = 0; i < e->nparts; i++) {
        mg_mesh m;
        mg_mesh_stats st;
        mg_mesh_opts o = {0};
        double t0 = cpu_s();
        mg_status ms = mg_eval_part_mesh(&e->parts[i], &o, &m, &st, &err);
        double t1 = cpu_s(), exact = NAN;
        if (ms != MG_OK) {
            printf("%-36s %-6s %-9s mesh error: %s\n", base, label, e->parts[i].src->name, err.msg);
            continue;
        }
        mg_eval_part_volume(&e->parts[i], -1, &exact, NULL, &err);
        mg_mesh_check ck;
        mg_mesh_validate(&m, &ck);
        double rel = (ck.volume - exact) / exact;
        size_t mc = mg_mesh_components(&m), pc = 0;
        mg_eval_part_components(&e->parts[i], -1, 0.5, &pc, &err);
        printf("%-36s %-6s %-9s %-6s %7zu tris %7.3f cpu-s  mesh %12.3f  exact %12.3f  %+.5f %%  %s  components %zu/%zu\n",
               base, label, e->parts[i].src->name, mg_mesh_method_name(st.method), m.nt, t1 - t0,
               ck.volume, exact, 100 * rel, ck.ok ? "closed" : "NOT CLOSED", mc, pc);
        sw->comp_ok += mc == pc;
        sw->parts++;
        sw->closed += ck.ok;
        sw->layers += st.method != MG_MESH_GRID;
        sw->tris += m.nt;
        sw->secs += t1 - t0;
        sw->worst = fmax(sw->worst, fabs(rel));
        if (i < 64) {
            vm[i] = ck.volume;
            vx[i] = exact;
        }
        mg_mesh_free(&m);
    }
    /* parts of equal exact volume (mirror or rotated copies, e.g. kanawa's members):
     * their mesh volumes should agree too */
    for (size_t a = 0; a < e->nparts && a < 64; a++)
        for (size_t b = a + 1; b < e->nparts && b < 64; b++)
            if (fabs(vx[a] - vx[b]) <= 1e-7 * vx[a]) {
                double d = fabs(vm[a] - vm[b]) / vx[a];
                printf("%-36s %-6s %s = %s (equal exact volumes): meshes differ by %.6f %%\n", base, label,
                       e->parts[a].src->name, e->parts[b].src->name, 100 * d);
                sw->pairs++;
                sw->pair_worst = fmax(sw->pair_worst, d);
            }
    mg_eval_free(e);
    mg_joint_free(j);
}

/* one loop as OpenSCAD points, arcs flattened to chord error tol */
static void scad_loop(FILE *f, const mg_loop *lp, double tol, size_t *np)
{
    for (size_t i = 0; i < lp->n; i++) {
        mg_vertex a = lp->v[i];
        fprintf(f, "[%.10g,%.10g],", a.x, a.y);
        (*np)++;
        mg_arc arc;
        if (a.bulge != 0 && mg_seg_arc(a, lp->v[(i + 1) % lp->n], &arc)) {
            double x = 1 - tol / arc.r, dt = x > -1 ? 2 * acos(x) : MG_PI;
            int n = (int)ceil(fabs(arc.sweep) / dt);
            for (int k = 1; k < n; k++) {
                double ang = arc.a0 + arc.sweep * k / n;
                fprintf(f, "[%.10g,%.10g],", arc.c.x + arc.r * cos(ang), arc.c.y + arc.r * sin(ang));
                (*np)++;
            }
        }
    }
}

static void scad_prism(FILE *f, const mg_prism *pr, double tol, double far)
{
    const mg_frame *F = &pr->frame;
    double z0 = pr->zlo, z1 = isfinite(pr->zhi) ? pr->zhi : far;
    fprintf(f, "multmatrix([[%.12g,%.12g,%.12g,%.12g],[%.12g,%.12g,%.12g,%.12g],[%.12g,%.12g,%.12g,%.12g],[0,0,0,1]])\n",
            F->u.x, F->v.x, F->n.x, F->origin.x, F->u.y, F->v.y, F->n.y, F->origin.y, F->u.z, F->v.z, F->n.z, F->origin.z);
    fprintf(f, "  translate([0,0,%.12g]) linear_extrude(height=%.12g) polygon(points=[", z0, z1 - z0);
    size_t np = 0, *start = malloc((pr->shape.n + 1) * sizeof *start);
    for (size_t l = 0; l < pr->shape.n && start; l++) {
        start[l] = np;
        scad_loop(f, &pr->shape.loops[l], tol, &np);
    }
    fprintf(f, "], paths=[");
    for (size_t l = 0; l < pr->shape.n && start; l++) {
        size_t e = l + 1 < pr->shape.n ? start[l + 1] : np;
        fprintf(f, "[");
        for (size_t k = start[l]; k < e; k++)
            fprintf(f, "%zu,", k);
        fprintf(f, "],");
    }
    fprintf(f, "]);\n");
    free(start);
}

static int write_scad(const char *path, double r, double tol, const char *dir)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_eval *e = NULL;
    if (mg_mxg_load(path, NULL, 0, &j, &err) != MG_OK || mg_eval_new(j, r, MG_CUTS_OPENED, 0, &e, &err) != MG_OK) {
        fprintf(stderr, "mesh_bench: %s\n", err.msg);
        return 1;
    }
    for (size_t i = 0; i < e->nparts; i++) {
        const mg_eval_part *p = &e->parts[i];
        char out[2048];
        snprintf(out, sizeof out, "%s/%s.scad", dir, p->src->name);
        FILE *f = fopen(out, "w");
        if (!f)
            return 1;
        double far = 4 * (fabs(p->hi.x - p->lo.x) + fabs(p->hi.y - p->lo.y) + fabs(p->hi.z - p->lo.z));
        fprintf(f, "// %s, part %s, r = %g, arcs flattened to %g mm\ndifference() {\n", path, p->src->name, r, tol);
        scad_prism(f, &p->stock, tol, far);
        for (size_t c = 0; c < p->ncuts; c++)
            scad_prism(f, &p->cuts[c], tol, far);
        fprintf(f, "}\n");
        fclose(f);
        mg_mesh m;
        mg_mesh_stats st;
        /* the same chord sagitta: migumi's arc grid has sagitta <= 0.6 T */
        mg_mesh_opts o = {.tolerance = tol / 0.6};
        double t0 = cpu_s();
        if (mg_eval_part_mesh(p, &o, &m, &st, &err) != MG_OK)
            return 1;
        printf("%s: migumi %s mesher (T = %g) %zu triangles %.4f cpu-s, volume %.3f mm^3\n", out,
               mg_mesh_method_name(st.method), o.tolerance, m.nt, cpu_s() - t0, mg_mesh_volume(&m));
        mg_mesh_free(&m);
    }
    mg_eval_free(e);
    mg_joint_free(j);
    return 0;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

static int sweep_all(const char *dir, const char *optdir)
{
    DIR *d = opendir(dir);
    if (!d) {
        fprintf(stderr, "mesh_bench: cannot open %s\n", dir);
        return 1;
    }
    char *names[256];
    size_t n = 0;
    struct dirent *de;
    while ((de = readdir(d)) && n < 256) {
        size_t len = strlen(de->d_name);
        if (len > 4 && !strcmp(de->d_name + len - 4, ".mxg"))
            names[n++] = strdup(de->d_name);
    }
    closedir(d);
    qsort(names, n, sizeof *names, cmp_str);
    sweep sw[3] = {{0}};
    const char *labels[3] = {"r0", "r3.175", "opt"};
    for (size_t k = 0; k < n; k++) {
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, names[k]);
        sweep_joint(path, labels[0], 0, MG_CUTS_OPENED, &sw[0]);
        sweep_joint(path, labels[1], 3.175, MG_CUTS_OPENED, &sw[1]);
        if (optdir) {
            snprintf(path, sizeof path, "%s/%s", optdir, names[k]);
            sweep_joint(path, labels[2], 3.175, MG_CUTS_AS_WRITTEN, &sw[2]);
        }
        free(names[k]);
    }
    for (int v = 0; v < 3; v++)
        if (sw[v].parts)
            printf("summary %-6s: %zu parts, %zu closed, %zu with the model's components, %zu exact / %zu grid, "
                   "%zu triangles, %.2f cpu-s, worst volume error %.5f %%, %zu equal-volume pairs within %.6f %%\n",
                   labels[v], sw[v].parts, sw[v].closed, sw[v].comp_ok, sw[v].layers, sw[v].parts - sw[v].layers,
                   sw[v].tris, sw[v].secs, 100 * sw[v].worst, sw[v].pairs, 100 * sw[v].pair_worst);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc > 5 && !strcmp(argv[1], "--scad"))
        return write_scad(argv[2], atof(argv[3]), atof(argv[4]), argv[5]);
    if (argc > 2 && !strcmp(argv[1], "--all"))
        return sweep_all(argv[2], argc > 3 ? argv[3] : NULL);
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
