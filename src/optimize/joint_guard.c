/* The joint-level guard of the gradient method (docs/optimize.md §2 step 9).
 *
 * The slice guard compares slice areas on the representative planes only, so a joint
 * can end worse than MO in 3D (kanawa-tsugi: every slice better or kept, the 3D V
 * worse), and the slice V that chose between the descent, the restart and the baselines
 * on a plane is a proxy for the 3D V (okkake-daisen-tsugi: the restart lowered the slice
 * V and raised the 3D V from 148.66 to 372.62 mm^3). This guard measures what bench
 * measures, the exact 3D V of the model as written against the design, and keeps per
 * cut whichever of {the slice stage's choice, MO's cut, the slice stage's other
 * candidates (joint_guard.h)} gives the lower V (an added cut on a mating part: also
 * dropped). Every candidate cut is millable as written on its own (a dilated path, or
 * open(profile, r_i)), so every combination is millable. With the ODF initialisation the
 * ODF model, taken whole, is one more candidate where it is millable as written. */
#include "optimize/joint_guard.h"

#include "migumi/analysis.h"
#include "optimize/flip.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define GUARD_PASSES 3
#define GUARD_EPS 1e-6 /* mm^3: a switch must lower V (or D at equal V) by more */
#define GUARD_NC (2 + OPT_ALT_N) /* choices: 0 the slice stage's, 1 MO (or dropped), 2 + t alt t */

typedef struct tried {
    unsigned char *ch; /* nunits */
    double V, D;
} tried;

typedef struct guard {
    const mg_joint *j0, *grad, *mo;
    const mg_eval *design;
    const opt_guard_alts *alts; /* may be NULL */
    double r;
    size_t nunits;
    size_t *part, *cut; /* unit u = cut `cut[u]` of part `part[u]` in grad */
    tried *seen;        /* every choice vector evaluated, with its V and D */
    size_t nseen, capseen;
    unsigned char *no_air; /* per unit: its air opening is not millable as written */
} guard;

void opt_guard_alts_free(opt_guard_alts *a)
{
    if (!a)
        return;
    for (size_t i = 0; a->alt && i < a->n * OPT_ALT_N; i++)
        mg_csg_free(a->alt[i]);
    free(a->alt);
    free(a->slice);
    memset(a, 0, sizeof *a);
}

static const mg_csg *alt_of(const guard *g, size_t u, int c)
{
    if (c < 2 || !g->alts || u >= g->alts->n)
        return NULL;
    return g->alts->alt[u * OPT_ALT_N + (size_t)(c - 2)];
}

static bool has_choice(const guard *g, size_t u, int c)
{
    if (c == 2 + OPT_ALT_AIR && g->no_air && g->no_air[u])
        return false;
    return c < 2 || alt_of(g, u, c) != NULL;
}

static mg_status guard_model(const guard *g, const unsigned char *ch, mg_joint **out, mg_error *err);

/* The air openings that are not millable as written (the stock's section may change
 * across a cut's depth more than air_open's five samples see) are left out: each one is
 * tested in the model with only that cut switched, by the analysis' millability test. */
static mg_status air_millable(guard *g, unsigned char *ch, mg_joint_opt_report *rep, mg_error *err)
{
    mg_status st = MG_OK;
    rep->guard_air_unmillable = 0;
    for (size_t u = 0; u < g->nunits && st == MG_OK; u++) {
        if (!alt_of(g, u, 2 + OPT_ALT_AIR))
            continue;
        memset(ch, 0, g->nunits);
        ch[u] = 2 + OPT_ALT_AIR;
        mg_joint *m = NULL;
        mg_eval *an = NULL;
        mg_mill_report mr = {0};
        st = guard_model(g, ch, &m, err);
        if (st == MG_OK)
            st = mg_eval_new(m, g->r, MG_CUTS_AS_WRITTEN, 0, &an, err);
        if (st == MG_OK)
            st = mg_millability(an, NAN, 0, &mr, err);
        for (size_t i = 0; st == MG_OK && i < mr.ncuts; i++)
            if (mr.cuts[i].part == g->part[u] && mr.cuts[i].cut == g->cut[u] && !mr.cuts[i].millable) {
                g->no_air[u] = 1;
                rep->guard_air_unmillable++;
            }
        mg_mill_report_free(&mr);
        mg_eval_free(an);
        mg_joint_free(m);
    }
    memset(ch, 0, g->nunits);
    return st;
}

static long slice_of(const guard *g, size_t u) { return g->alts && u < g->alts->n ? g->alts->slice[u] : -1; }

/* The model for a choice vector. */
static mg_status guard_model(const guard *g, const unsigned char *ch, mg_joint **out, mg_error *err)
{
    mg_joint *m = mg_joint_clone(g->grad);
    if (!m)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t u = 0; u < g->nunits; u++) {
        if (!ch[u])
            continue;
        mg_cut *c = &m->parts[g->part[u]].cuts[g->cut[u]];
        const mg_csg *src = ch[u] >= 2 ? alt_of(g, u, ch[u]) : NULL;
        if (ch[u] == 1 && g->cut[u] < g->j0->parts[g->part[u]].ncuts)
            src = g->mo->parts[g->part[u]].cuts[g->cut[u]].profile;
        mg_csg_free(c->profile);
        c->profile = src ? mg_csg_clone(src) : NULL;
        if (src && !c->profile) {
            mg_joint_free(m);
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        }
    }
    /* drop the added cuts switched off (their profile is NULL now) */
    for (size_t k = 0; k < m->nparts; k++) {
        mg_part *p = &m->parts[k];
        size_t o = 0;
        for (size_t c = 0; c < p->ncuts; c++) {
            if (p->cuts[c].profile)
                p->cuts[o++] = p->cuts[c];
            else
                free(p->cuts[c].name);
        }
        p->ncuts = o;
    }
    *out = m;
    return MG_OK;
}

static mg_status remember(guard *g, const unsigned char *ch, double V, double D, mg_error *err)
{
    if (g->nseen == g->capseen) {
        size_t cap = g->capseen ? 2 * g->capseen : 32;
        tried *t = realloc(g->seen, cap * sizeof *t);
        if (!t)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        g->seen = t;
        g->capseen = cap;
    }
    unsigned char *c = malloc(g->nunits + 1);
    if (!c)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    memcpy(c, ch, g->nunits);
    g->seen[g->nseen++] = (tried){c, V, D};
    return MG_OK;
}

/* V and D of the model for ch; a choice vector already evaluated is not evaluated again
 * (the evaluation is deterministic, so this changes no result). */
static mg_status guard_eval(guard *g, const unsigned char *ch, double *V, double *D, mg_error *err)
{
    for (size_t i = 0; i < g->nseen; i++)
        if (!memcmp(g->seen[i].ch, ch, g->nunits)) {
            *V = g->seen[i].V;
            *D = g->seen[i].D;
            return MG_OK;
        }
    mg_joint *m = NULL;
    mg_status st = guard_model(g, ch, &m, err);
    mg_coupling_opts co = mg_coupling_opts_default();
    co.voxels = OPT_GUARD_VOXELS;
    mg_model_eval ev;
    if (st == MG_OK)
        st = mg_evaluate_model(m, g->design, g->r, &co, false, &ev, err);
    if (st == MG_OK) {
        *V = ev.violation;
        *D = ev.deviation;
        st = remember(g, ch, *V, *D, err);
    }
    mg_joint_free(m);
    return st;
}

static bool better(double V, double D, double bV, double bD)
{
    return V < bV - GUARD_EPS || (fabs(V - bV) <= GUARD_EPS && D < bD - GUARD_EPS);
}

/* Try the choice vector t against the best so far (ch, *bV, *bD): taken when better. */
static mg_status try_choice(guard *g, unsigned char *ch, const unsigned char *t, double *bV, double *bD,
                            bool *moved, mg_error *err)
{
    if (!memcmp(t, ch, g->nunits))
        return MG_OK;
    double V, D;
    mg_status st = guard_eval(g, t, &V, &D, err);
    if (st == MG_OK && better(V, D, *bV, *bD)) {
        memcpy(ch, t, g->nunits);
        *bV = V;
        *bD = D;
        *moved = true;
    }
    return st;
}

/* The best uniform choice: every cut its choice c where it has one (else the slice
 * stage's), for every c below nc; all-gradient (c = 0) first, so that it wins ties. */
static mg_status guard_start(guard *g, int nc, unsigned char *ch, unsigned char *t, mg_joint_opt_report *rep,
                             double *bV, double *bD, mg_error *err)
{
    memset(ch, 0, g->nunits);
    mg_status st = guard_eval(g, ch, bV, bD, err);
    rep->guard_V_gradient = *bV;
    for (int c = 1; c < nc && st == MG_OK; c++) {
        bool any = false;
        for (size_t u = 0; u < g->nunits; u++) {
            t[u] = has_choice(g, u, c) ? (unsigned char)c : 0;
            any = any || t[u];
        }
        if (!any)
            continue;
        bool moved = false;
        st = try_choice(g, ch, t, bV, bD, &moved, err);
        if (st == MG_OK && c == 1) {
            double Dm;
            st = guard_eval(g, t, &rep->guard_V_mo, &Dm, err); /* a lookup: evaluated just now */
        }
    }
    return st;
}

/* Passes of switches among the choices below nc from ch: the cuts of one slice set
 * together (mating cuts were optimised together), then single cuts. */
static mg_status guard_passes(guard *g, int nc, unsigned char *ch, unsigned char *t, double *pbV, double *pbD,
                              mg_error *err)
{
    double bV = *pbV, bD = *pbD;
    mg_status st = MG_OK;
    for (int pass = 0; pass < GUARD_PASSES && st == MG_OK; pass++) {
        bool moved = false;
        for (size_t u = 0; u < g->nunits && st == MG_OK; u++) {
            long s = slice_of(g, u);
            bool first = s >= 0;
            for (size_t w = 0; w < u && first; w++)
                first = slice_of(g, w) != s;
            for (int c = 0; first && c < nc && st == MG_OK; c++) {
                memcpy(t, ch, g->nunits);
                for (size_t w = u; w < g->nunits; w++)
                    if (slice_of(g, w) == s && has_choice(g, w, c))
                        t[w] = (unsigned char)c;
                st = try_choice(g, ch, t, &bV, &bD, &moved, err);
            }
        }
        for (size_t u = 0; u < g->nunits && st == MG_OK; u++)
            for (int c = 0; c < nc && st == MG_OK; c++) {
                if (c == ch[u] || !has_choice(g, u, c))
                    continue;
                memcpy(t, ch, g->nunits);
                t[u] = (unsigned char)c;
                st = try_choice(g, ch, t, &bV, &bD, &moved, err);
            }
        if (!moved)
            break;
    }
    *pbV = bV;
    *pbD = bD;
    return st;
}

/* From the best uniform choice, passes of switches; then, from that result, every cut's
 * air opening all at once and passes with it among the choices. */
static mg_status guard_search(guard *g, unsigned char *ch, mg_joint_opt_report *rep, double *bestD, mg_error *err)
{
    double bV, bD;
    unsigned char *t = malloc(g->nunits + 1);
    if (!t)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    const int air = 2 + OPT_ALT_AIR;
    mg_status st = air_millable(g, ch, rep, err);
    if (st == MG_OK)
        st = guard_start(g, air, ch, t, rep, &bV, &bD, err);
    if (st == MG_OK)
        st = guard_passes(g, air, ch, t, &bV, &bD, err);
    bool any = false;
    for (size_t u = 0; u < g->nunits; u++) {
        t[u] = has_choice(g, u, air) ? (unsigned char)air : ch[u];
        any = any || t[u] == air;
    }
    bool moved = false;
    if (st == MG_OK && any)
        st = try_choice(g, ch, t, &bV, &bD, &moved, err);
    if (st == MG_OK && any)
        st = guard_passes(g, GUARD_NC, ch, t, &bV, &bD, err);
    free(t);
    rep->guard_V = bV;
    *bestD = bD;
    return st;
}

/* With the ODF initialisation, the ODF model itself (mg_baseline) is the last candidate:
 * taken whole when it is millable as written and better (V, then D) than the per-cut
 * choice; the method is then never worse than its own initialisation where that can be
 * milled. *use is set when it is taken (*out = the model). */
static mg_status guard_odf(const guard *g, double bV, double bD, bool *use, mg_joint **out, mg_joint_opt_report *rep,
                           mg_error *err)
{
    *use = false;
    *out = NULL;
    rep->guard_V_odf = NAN;
    mg_joint *odf = NULL;
    mg_status st = mg_baseline(g->j0, MG_METHOD_ODF, g->r, &odf, err);
    mg_coupling_opts co = mg_coupling_opts_default();
    co.voxels = OPT_GUARD_VOXELS;
    mg_model_eval ev;
    if (st == MG_OK)
        st = mg_evaluate_model(odf, g->design, g->r, &co, true, &ev, err);
    if (st == MG_OK && ev.millable) {
        rep->guard_V_odf = ev.violation;
        if (better(ev.violation, ev.deviation, bV, bD)) {
            *use = true;
            odf->tool_radius = g->r;
            *out = odf;
            return MG_OK;
        }
    }
    mg_joint_free(odf);
    return st;
}

static void count_choices(const guard *g, const unsigned char *ch, mg_joint_opt_report *rep)
{
    rep->guard_mo_cuts = rep->guard_dropped = rep->guard_alt_cuts = rep->guard_air_cuts = 0;
    for (size_t u = 0; u < g->nunits; u++) {
        rep->guard_air_cuts += ch[u] == 2 + OPT_ALT_AIR;
        if (ch[u] >= 2)
            rep->guard_alt_cuts++;
        else if (ch[u] == 1 && g->cut[u] < g->j0->parts[g->part[u]].ncuts)
            rep->guard_mo_cuts++;
        else if (ch[u] == 1)
            rep->guard_dropped++;
    }
}

mg_status opt_joint_guard(const mg_joint *j0, double r, bool with_odf, const opt_guard_alts *alts, mg_memo *memo,
                          mg_joint **model, mg_joint_opt_report *rep, mg_error *err)
{
    double bD = 0.0;
    bool use_odf = false;
    guard g = {.j0 = j0, .grad = *model, .r = r, .alts = alts};
    mg_joint *mo = NULL;
    mg_eval *design = NULL;
    unsigned char *ch = NULL;
    mg_memo *own = memo ? NULL : mg_memo_new(FLIP_MEMO_VERTS);
    mg_status st = memo || own ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    if (st == MG_OK)
        st = mg_baseline(j0, MG_METHOD_MO, r, &mo, err);
    if (st == MG_OK)
        st = mg_eval_new(j0, 0, MG_CUTS_DESIGN, 0, &design, err);
    if (st == MG_OK)
        mg_eval_set_memo(design, memo ? memo : own); /* the models' sections too (mg_evaluate_model) */
    for (size_t k = 0; st == MG_OK && k < j0->nparts; k++)
        g.nunits += (*model)->parts[k].ncuts;
    g.part = calloc(g.nunits + 1, sizeof *g.part);
    g.cut = calloc(g.nunits + 1, sizeof *g.cut);
    g.no_air = calloc(g.nunits + 1, 1);
    ch = calloc(g.nunits + 1, 1);
    if (st == MG_OK && (!g.part || !g.cut || !g.no_air || !ch))
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    if (st == MG_OK) {
        size_t u = 0;
        for (size_t k = 0; k < j0->nparts; k++)
            for (size_t c = 0; c < (*model)->parts[k].ncuts; c++, u++) {
                g.part[u] = k;
                g.cut[u] = c;
            }
        g.mo = mo;
        g.design = design;
        st = guard_search(&g, ch, rep, &bD, err);
    }
    mg_joint *best = NULL;
    rep->guard_V_odf = NAN;
    if (st == MG_OK && with_odf)
        st = guard_odf(&g, rep->guard_V, bD, &use_odf, &best, rep, err);
    if (st == MG_OK && use_odf) {
        rep->guard_V = rep->guard_V_odf;
        memset(ch, 0, g.nunits);
    }
    rep->guard_odf = use_odf;
    if (st == MG_OK && !use_odf)
        st = guard_model(&g, ch, &best, err);
    if (st == MG_OK) {
        rep->guard_checked = true;
        count_choices(&g, ch, rep);
        rep->guard_evals = g.nseen;
        mg_joint_free(*model);
        *model = best;
    }
    for (size_t i = 0; i < g.nseen; i++)
        free(g.seen[i].ch);
    free(g.seen);
    free(g.part);
    free(g.cut);
    free(g.no_air);
    free(ch);
    mg_eval_free(design);
    mg_memo_free(own);
    mg_joint_free(mo);
    return st;
}
