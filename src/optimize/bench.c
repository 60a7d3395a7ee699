/* The benchmark runner (`migumi bench`): every method on a joint, measured by the same
 * code (mg_evaluate_model against the design, the assembly check, setups and bits), and
 * the summary statistics beside the paper's published values. The CLI only prints. */
#include "migumi/analysis.h"
#include "migumi/optimize.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define BENCH_MEMO_VERTS ((size_t)4 << 20) /* vertices of sections the memo holds (about 100 MB) */

static const char *const method_names[MG_BENCH_COUNT] = {
    "design", "mo", "odf", "dogbone", "tbone", "ours", "gradient", "gradient-no-ls", "gradient-no-lp",
    "gradient-no-locc", "gradient-no-ramp", "gradient-no-odf"};

static bool is_gradient(mg_bench_method m) { return m >= MG_BENCH_GRADIENT && m <= MG_BENCH_GRAD_NO_ODF; }

/* The paper's protocol (Table 2): the full method is ODF initialisation at r_start r,
 * every loss, the gradual radius; each ablation removes one component. */
static mg_opt_method gradient_setup(mg_bench_method m, mg_opt_options *o)
{
    switch (m) {
    case MG_BENCH_GRAD_NO_S: o->lambda_s = 0.0; break;
    case MG_BENCH_GRAD_NO_P: o->lambda_p = 0.0; break;
    case MG_BENCH_GRAD_NO_OCC: o->lambda_occ = 0.0; break;
    case MG_BENCH_GRAD_NO_RAMP: o->r_start = 1.0; break;
    case MG_BENCH_GRAD_NO_ODF: return MG_OPT_GRADIENT_MO;
    default: break;
    }
    return MG_OPT_GRADIENT_ODF;
}

const char *mg_bench_method_name(mg_bench_method m)
{
    return m >= 0 && m < MG_BENCH_COUNT ? method_names[m] : "?";
}

mg_bench_opts mg_bench_opts_default(void)
{
    mg_bench_opts o;
    memset(&o, 0, sizeof o);
    o.radius = MG_DEFAULT_TOOL_RADIUS;
    o.voxels = 32; /* the voxel metrics are not reported: keep their grid coarse */
    for (int m = 0; m < MG_BENCH_COUNT; m++)
        o.want[m] = !is_gradient((mg_bench_method)m); /* the gradient method takes minutes: asked for by name */
    o.init = MG_OPT_FLIP;
    return o;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* the file name without folder and extension */
static void stem_of(const char *path, char *buf, size_t cap)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(buf, cap, "%s", b);
    char *dot = strrchr(buf, '.');
    if (dot && dot != buf)
        *dot = 0;
}

/* setups (distinct cut normals per part, summed) and distinct bit radii of a model */
static void count_setups_bits(const mg_joint *j, double r, size_t *setups, size_t *bits)
{
    double seen[64];
    *setups = *bits = 0;
    for (size_t k = 0; k < j->nparts; k++) {
        *setups += mg_part_setups(&j->parts[k]);
        for (size_t c = 0; c < j->parts[k].ncuts; c++) {
            double b = mg_cut_radius(j, &j->parts[k].cuts[c], r);
            bool dup = false;
            for (size_t q = 0; q < *bits && !dup; q++)
                dup = fabs(seen[q] - b) < 1e-9;
            if (!dup && *bits < 64)
                seen[(*bits)++] = b;
        }
    }
}

static void cell_error(mg_bench_cell *c, const mg_error *e)
{
    mg_error_format(e, c->error, sizeof c->error);
}

static void bench_method(const mg_joint *j, const mg_eval *design, mg_bench_method m, const mg_bench_opts *ba,
                         mg_bench_cell *c)
{
    double t0 = now_s();
    mg_error err;
    mg_error_clear(&err);
    mg_joint *model = NULL;
    mg_status st;
    int assembles = -1; /* known from the optimiser's own check: 0 or 1 */
    if (m == MG_BENCH_OURS || is_gradient(m)) {
        mg_opt_options o;
        mg_opt_options_default(&o);
        if (ba->iterations > 0)
            o.iterations = ba->iterations;
        if (ba->bit > 0 && m == MG_BENCH_OURS) {
            o.bits = &ba->bit;
            o.nbits = 1;
        }
        mg_joint_opt_report rep;
        memset(&rep, 0, sizeof rep);
        o.refine = m == MG_BENCH_OURS && ba->refine;
        o.memo = mg_eval_memo(design); /* the evaluation below slices the result again */
        mg_opt_method how = is_gradient(m) ? gradient_setup(m, &o) : ba->init;
        st = mg_joint_optimize(j, ba->radius, how, &o, &model, &rep, &err);
        /* the flip method checked the assembly of the very model it returns */
        if (!st && how == MG_OPT_FLIP && !o.refine && rep.fit_checked)
            assembles = rep.assembles;
    } else {
        static const mg_method map[] = {MG_METHOD_DESIGN, MG_METHOD_MO, MG_METHOD_ODF, MG_METHOD_DOGBONE,
                                        MG_METHOD_TBONE};
        st = mg_baseline(j, map[m], ba->radius, &model, &err);
    }
    if (st) {
        c->unavailable = st == MG_ERR_UNSUPPORTED;
        cell_error(c, &err);
        c->secs = now_s() - t0;
        return;
    }
    mg_model_eval ev;
    mg_coupling_opts co = mg_coupling_opts_default(); co.tau = ba->tau; co.voxels = ba->voxels;
    st = mg_evaluate_model(model, design, ba->radius, &co, true, &ev, &err);
    if (st) {
        cell_error(c, &err);
    } else {
        c->ok = true;
        c->millable = ev.millable;
        c->coupled = ev.coupled;
        c->V = ev.violation;
        c->D = ev.deviation;
        mg_assembly_report as;
        mg_assembly_opts ao = mg_assembly_opts_default();
        ao.memo = mg_eval_memo(design); /* the evaluation's sections, as far as they match */
        if (assembles >= 0) {
            c->assembles = assembles != 0;
            c->fits = c->assembles && ev.coupled;
        } else if (mg_assembly_check(model, &ao, &as, &err) == MG_OK) {
            c->assembles = as.ok;
            c->fits = as.ok && ev.coupled;
        }
        count_setups_bits(model, ba->radius, &c->setups, &c->bits);
    }
    mg_joint_free(model);
    c->secs = now_s() - t0;
}

/* row->end_grain: where the joint file allows end-grain setups (the report says so) */
static void note_end_grain(const mg_joint *j, mg_bench_row *row)
{
    size_t n = 0, len = 0;
    for (size_t i = 0; i < j->nparts; i++)
        n += j->parts[i].allow_end_grain;
    if (n == 0)
        return;
    if (n == j->nparts) {
        snprintf(row->end_grain, sizeof row->end_grain, "every part");
        return;
    }
    for (size_t i = 0; i < j->nparts && len < sizeof row->end_grain; i++)
        if (j->parts[i].allow_end_grain)
            len += (size_t)snprintf(row->end_grain + len, sizeof row->end_grain - len, "%s%s", len ? ", " : "",
                                    j->parts[i].name);
}

void mg_bench_joint_file(const char *path, const mg_bench_opts *ba, mg_bench_row *row)
{
    stem_of(path, row->name, sizeof row->name);
    row->end_grain[0] = '\0';
    mg_error err;
    mg_error_clear(&err);
    mg_joint *j = NULL;
    mg_eval *design = NULL;
    mg_memo *memo = NULL;
    mg_status st = mg_mxg_load(path, NULL, 0, &j, &err);
    if (!st) {
        note_end_grain(j, row);
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &design, &err);
    }
    /* the methods' evaluations slice the same design (and often the same parts) at
     * mostly the same heights: one memo of sections for all of them */
    if (!st && (memo = mg_memo_new(BENCH_MEMO_VERTS)) != NULL)
        mg_eval_set_memo(design, memo);
    for (int m = 0; m < MG_BENCH_COUNT; m++) {
        mg_bench_cell *c = &row->m[m];
        c->run = ba->want[m];
        if (!c->run)
            continue;
        if (st) {
            cell_error(c, &err);
            continue;
        }
        bench_method(j, design, (mg_bench_method)m, ba, c);
    }
    mg_eval_free(design);
    mg_memo_free(memo);
    mg_joint_free(j);
}

static double median(double *v, size_t n)
{
    if (n == 0)
        return NAN;
    qsort(v, n, sizeof *v, mg_cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void mg_bench_summarise(const mg_bench_row *rows, size_t n, mg_bench_method m, mg_bench_summary *s)
{
    memset(s, 0, sizeof *s);
    double *V = malloc((n ? n : 1) * sizeof *V), *D = malloc((n ? n : 1) * sizeof *D);
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        const mg_bench_cell *c = &rows[i].m[m];
        if (!c->run)
            continue;
        s->n++;
        s->total += c->secs;
        if (!c->ok) {
            s->failed++;
            continue;
        }
        s->evaluated++;
        s->millable += c->millable;
        s->coupled += c->coupled;
        s->assembles += c->assembles;
        s->fits += c->fits;
        if (V && D) {
            V[k] = c->V;
            D[k] = c->D;
            k++;
        }
    }
    s->medV = V && D ? median(V, k) : NAN;
    s->medD = V && D ? median(D, k) : NAN;
    free(V);
    free(D);
}

/* the paper's published numbers (Table 1: %M, %C_tau; Table 2: median V, D of the full
 * method); NAN = not published */
void mg_bench_paper_values(mg_bench_method m, double *pm, double *pc, double *pv, double *pd)
{
    *pm = *pc = *pv = *pd = NAN;
    if (m == MG_BENCH_MO) {
        *pm = 100;
        *pc = 6.25;
    } else if (m == MG_BENCH_ODF) {
        *pm = 25;
        *pc = 96.87;
    } else if (m == MG_BENCH_OURS || m == MG_BENCH_GRADIENT) {
        *pm = 100;
        *pc = 90.62;
        *pv = 74.82;
        *pd = 456.14;
    } else if (is_gradient(m)) {
        /* Table 2, paper-notes §8: without L_S, L_P, L_occ, gradual r, ODF initialisation */
        static const double tv[] = {138.23, 120.56, 83.16, 142.11, 238.64};
        static const double td[] = {483.52, 474.60, 543.27, 488.96, 569.59};
        *pv = tv[m - MG_BENCH_GRAD_NO_S];
        *pd = td[m - MG_BENCH_GRAD_NO_S];
    }
}
