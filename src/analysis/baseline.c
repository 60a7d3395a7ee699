/* Baselines: MO (opening only), ODF (opening and diff-flip), dogbone and T-bone corner
 * relief. Each builds a new joint model whose cuts are evaluated with MG_AN_EXACT. */
#include "an_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *mg_method_name(mg_method m)
{
    switch (m) {
    case MG_METHOD_DESIGN: return "design";
    case MG_METHOD_MO: return "mo";
    case MG_METHOD_ODF: return "odf";
    case MG_METHOD_DOGBONE: return "dogbone";
    case MG_METHOD_TBONE: return "tbone";
    }
    return "?";
}

bool mg_method_parse(const char *s, mg_method *out)
{
    static const char *names[] = {"design", "mo", "odf", "dogbone", "tbone"};
    for (int k = 0; k < 5; k++)
        if (s && strcmp(s, names[k]) == 0) {
            *out = (mg_method)k;
            return true;
        }
    if (s && strcmp(s, "t-bone") == 0) {
        *out = MG_METHOD_TBONE;
        return true;
    }
    return false;
}

/* ------------------------------------------------------------------ clone */

static char *dup_or_null(const char *s, bool *ok)
{
    if (!s)
        return NULL;
    char *d = mg_strdup(s);
    if (!d)
        *ok = false;
    return d;
}

mg_joint *mg_joint_clone(const mg_joint *j)
{
    mg_joint *c = mg_joint_new();
    if (!c)
        return NULL;
    bool ok = true;
    c->meta.name = dup_or_null(j->meta.name, &ok);
    c->meta.japanese = dup_or_null(j->meta.japanese, &ok);
    c->meta.family = dup_or_null(j->meta.family, &ok);
    c->meta.source = dup_or_null(j->meta.source, &ok);
    c->meta.description = dup_or_null(j->meta.description, &ok);
    c->units_inch = j->units_inch;
    c->tool_radius = j->tool_radius;
    if (j->nparts) {
        c->parts = calloc(j->nparts, sizeof *c->parts);
        if (!c->parts)
            goto fail;
        c->nparts = j->nparts;
        for (size_t i = 0; i < j->nparts && ok; i++) {
            const mg_part *s = &j->parts[i];
            mg_part *d = &c->parts[i];
            d->name = dup_or_null(s->name, &ok);
            d->line = s->line;
            d->col = s->col;
            d->stock = s->stock;
            d->stock.profile = NULL;
            if (s->stock.profile && !(d->stock.profile = mg_csg_clone(s->stock.profile)))
                ok = false;
            if (s->ncuts) {
                d->cuts = calloc(s->ncuts, sizeof *d->cuts);
                if (!d->cuts) {
                    ok = false;
                    break;
                }
                d->ncuts = s->ncuts;
                for (size_t k = 0; k < s->ncuts; k++) {
                    d->cuts[k] = s->cuts[k];
                    d->cuts[k].name = dup_or_null(s->cuts[k].name, &ok);
                    d->cuts[k].profile = NULL;
                    if (s->cuts[k].profile && !(d->cuts[k].profile = mg_csg_clone(s->cuts[k].profile)))
                        ok = false;
                }
            }
        }
    }
    if (j->nstates) {
        c->states = calloc(j->nstates, sizeof *c->states);
        if (!c->states)
            goto fail;
        c->nstates = j->nstates;
        for (size_t i = 0; i < j->nstates; i++) {
            c->states[i] = j->states[i];
            c->states[i].moves = NULL;
            if (j->states[i].nmoves) {
                c->states[i].moves = malloc(j->states[i].nmoves * sizeof *c->states[i].moves);
                if (!c->states[i].moves) {
                    c->states[i].nmoves = 0;
                    ok = false;
                    continue;
                }
                memcpy(c->states[i].moves, j->states[i].moves,
                       j->states[i].nmoves * sizeof *c->states[i].moves);
            }
        }
    }
    if (j->nparams) {
        c->params = calloc(j->nparams, sizeof *c->params);
        if (!c->params)
            goto fail;
        c->nparams = j->nparams;
        for (size_t i = 0; i < j->nparams; i++) {
            c->params[i] = j->params[i];
            c->params[i].name = dup_or_null(j->params[i].name, &ok);
        }
    }
    if (ok)
        return c;
fail:
    mg_joint_free(c);
    return NULL;
}

/* ------------------------------------------------------------------ helpers */

static mg_status wrap_open(mg_cut *c, double r, mg_error *err)
{
    mg_csg *o = mg_csg_new(MG_CSG_OPEN);
    if (!o)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    o->amount = r;
    o->line = c->profile ? c->profile->line : 0;
    o->col = c->profile ? c->profile->col : 0;
    mg_status st = mg_csg_add_kid(o, c->profile, err);
    if (st) {
        o->nkids = 0;
        mg_csg_free(o);
        return st;
    }
    c->profile = o;
    return MG_OK;
}

static mg_status append_cut(mg_part *p, const mg_cut *proto, const char *name, mg_csg *profile,
                            mg_error *err)
{
    mg_cut *nc = realloc(p->cuts, (p->ncuts + 1) * sizeof *nc);
    if (!nc) {
        mg_csg_free(profile);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    p->cuts = nc;
    mg_cut *c = &p->cuts[p->ncuts];
    memset(c, 0, sizeof *c);
    c->frame = proto->frame;
    c->depth = proto->depth;
    c->radius = NAN;
    c->profile = profile;
    c->name = mg_strdup(name);
    if (!c->name) {
        mg_csg_free(profile);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    p->ncuts++;
    return MG_OK;
}

/* unique cut name within a part */
static void unique_name(const mg_part *p, const char *base, char *out, size_t cap)
{
    snprintf(out, cap, "%s", base);
    for (int k = 2; k < 10000; k++) {
        bool clash = false;
        for (size_t c = 0; c < p->ncuts; c++)
            if (p->cuts[c].name && strcmp(p->cuts[c].name, out) == 0)
                clash = true;
        if (!clash)
            return;
        snprintf(out, cap, "%s_%d", base, k);
    }
}

/* Split a shape into components: each outer loop with the holes it directly holds. */
static mg_status components(const mg_shape *s, mg_shape **out, size_t *n, mg_error *err)
{
    *out = NULL;
    *n = 0;
    size_t nouter = 0;
    for (size_t l = 0; l < s->n; l++)
        if (mg_loop_signed_area(&s->loops[l]) > 0)
            nouter++;
    if (nouter == 0)
        return MG_OK;
    mg_shape *c = calloc(nouter, sizeof *c);
    size_t *oidx = calloc(nouter, sizeof *oidx);
    if (!c || !oidx) {
        free(c);
        free(oidx);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    mg_status st = MG_OK;
    for (size_t l = 0, k = 0; l < s->n && !st; l++)
        if (mg_loop_signed_area(&s->loops[l]) > 0) {
            oidx[k] = l;
            st = mg_shape_add_loop(&c[k++], &s->loops[l], err);
        }
    for (size_t l = 0; l < s->n && !st; l++) {
        if (mg_loop_signed_area(&s->loops[l]) > 0 || s->loops[l].n == 0)
            continue;
        mg_vec2 q = {s->loops[l].v[0].x, s->loops[l].v[0].y};
        /* the smallest outer containing the hole's first vertex (probe slightly inside) */
        size_t best = nouter;
        double barea = INFINITY;
        for (size_t k = 0; k < nouter; k++) {
            mg_shape one = {.loops = &s->loops[oidx[k]], .n = 1};
            double d = mg_shape_sdf(&one, q, NULL);
            double A = mg_loop_signed_area(&s->loops[oidx[k]]);
            if (d <= 1e-9 && A < barea) {
                barea = A;
                best = k;
            }
        }
        if (best < nouter)
            st = mg_shape_add_loop(&c[best], &s->loops[l], err);
    }
    free(oidx);
    if (st) {
        for (size_t k = 0; k < nouter; k++)
            mg_shape_free(&c[k]);
        free(c);
        return st;
    }
    *out = c;
    *n = nouter;
    return MG_OK;
}

static mg_status mo_model(const mg_joint *j, double radius, mg_joint **out, mg_error *err)
{
    mg_joint *m = mg_joint_clone(j);
    if (!m)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t i = 0; i < m->nparts; i++)
        for (size_t c = 0; c < m->parts[i].ncuts; c++) {
            mg_cut *cut = &m->parts[i].cuts[c];
            double rc = mg_cut_radius(j, &j->parts[i].cuts[c], radius);
            if (rc > 0 && cut->profile) {
                mg_status st = wrap_open(cut, rc, err);
                if (st) {
                    mg_joint_free(m);
                    return st;
                }
            }
        }
    *out = m;
    return MG_OK;
}

/* ------------------------------------------------------------------ ODF */

typedef struct flip {
    size_t a, c, b;
    mg_csg *profile; /* union of the flipped components */
} flip;

static mg_status odf_model(const mg_joint *j, double radius, mg_joint **out, mg_error *err)
{
    mg_joint *m = NULL;
    mg_status st = mo_model(j, radius, &m, err);
    if (st)
        return st;
    mg_an_joint *am = NULL, *ad = NULL;
    flip *fl = NULL;
    size_t nfl = 0, capfl = 0;
    st = mg_an_build(m, radius, MG_AN_EXACT, 0, &am, err);
    if (!st)
        st = mg_an_build(j, 0, MG_AN_EXACT, 0, &ad, err);
    for (size_t a = 0; a < j->nparts && !st; a++) {
        const mg_an_part *pa = &am->parts[a];
        for (size_t c = 0; c < pa->ncuts && !st; c++) {
            const mg_prism *po = &pa->cuts[c], *pd = &ad->parts[a].cuts[c];
            double rc = mg_cut_radius(j, &j->parts[a].cuts[c], radius);
            if (!(rc > 0))
                continue;
            /* the residual: what the opened cut leaves of the profile, limited to where
             * part a has material in every slice (inside its stock's projection, outside
             * the other cuts that remove whole columns there) */
            mg_shape R = {0}, R0 = {0}, sp = {0}, cover = {0};
            double ztop, zbot;
            st = an_stock_projection(pa, &po->frame, &sp, &ztop, &zbot, err);
            if (!st)
                st = an_bool(&pd->shape, &po->shape, MG_BOOL_DIFFERENCE, &R0, err);
            if (!st)
                st = an_bool(&R0, &sp, MG_BOOL_INTERSECTION, &R, err);
            if (!st)
                st = an_cover_cuts(pa, c, ztop, &cover, err);
            if (!st && cover.n)
                st = an_bool_acc(&R, &cover, MG_BOOL_DIFFERENCE, err);
            mg_shape_free(&R0);
            mg_shape_free(&sp);
            mg_shape_free(&cover);
            mg_shape *comp = NULL;
            size_t ncomp = 0;
            if (!st)
                st = components(&R, &comp, &ncomp, err);
            mg_shape_free(&R);
            for (size_t k = 0; k < ncomp && !st; k++) {
                const mg_shape *K = &comp[k];
                if (mg_shape_area(K) <= 1e-12)
                    continue;
                mg_sample *sm = NULL;
                size_t ns = 0;
                double eta = fmin(0.05, fmax(1e-4, 0.01 * rc));
                st = mg_shape_sample(K, fmin(0.25, rc / 8), &sm, &ns, err);
                bool *hit = calloc(j->nparts, sizeof *hit);
                if (!hit && !st)
                    st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                for (size_t s = 0; s < ns && !st; s++) {
                    mg_vec2 q = {sm[s].p.x - eta * sm[s].normal.x, sm[s].p.y - eta * sm[s].normal.y};
                    if (!mg_shape_contains(K, q))
                        continue;
                    for (int zk = 0; zk < 5; zk++) {
                        double z = po->zlo + (ztop - po->zlo) * (zk + 0.5) / 5;
                        mg_vec3 w = mg_frame_to_world(&po->frame, q.x, q.y, z);
                        if (!an_part_contains_local(pa, w))
                            continue;
                        for (size_t b = 0; b < j->nparts; b++)
                            if (b != a && !hit[b] && an_part_contains_local(&ad->parts[b], w))
                                hit[b] = true;
                    }
                }
                free(sm);
                for (size_t b = 0; b < j->nparts && !st && hit; b++) {
                    if (!hit[b])
                        continue;
                    mg_csg *leaf = an_shape_to_csg(K);
                    if (!leaf) {
                        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                        break;
                    }
                    size_t f = 0;
                    while (f < nfl && !(fl[f].a == a && fl[f].c == c && fl[f].b == b))
                        f++;
                    if (f == nfl) {
                        if (nfl == capfl) {
                            size_t nc = capfl ? 2 * capfl : 8;
                            flip *nf = realloc(fl, nc * sizeof *nf);
                            if (!nf) {
                                mg_csg_free(leaf);
                                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                                break;
                            }
                            fl = nf;
                            capfl = nc;
                        }
                        fl[nfl] = (flip){a, c, b, mg_csg_new(MG_CSG_UNION)};
                        if (!fl[nfl].profile) {
                            mg_csg_free(leaf);
                            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                            break;
                        }
                        nfl++;
                    }
                    st = mg_csg_add_kid(fl[f].profile, leaf, err);
                    if (st)
                        mg_csg_free(leaf);
                }
                free(hit);
            }
            for (size_t k = 0; k < ncomp; k++)
                mg_shape_free(&comp[k]);
            free(comp);
        }
    }
    mg_an_free(am);
    mg_an_free(ad);
    /* append the flipped cuts (exact profiles) in a fixed order */
    for (size_t f = 0; f < nfl; f++) {
        if (!st) {
            mg_csg *prof = fl[f].profile;
            if (prof->nkids == 1) {
                mg_csg *only = prof->kids[0];
                prof->nkids = 0;
                mg_csg_free(prof);
                prof = only;
            }
            fl[f].profile = NULL;
            char base[256], name[300];
            const char *an = j->parts[fl[f].a].name ? j->parts[fl[f].a].name : "part";
            const char *cn = j->parts[fl[f].a].cuts[fl[f].c].name ? j->parts[fl[f].a].cuts[fl[f].c].name : "cut";
            snprintf(base, sizeof base, "odf_%s_%s", an, cn);
            unique_name(&m->parts[fl[f].b], base, name, sizeof name);
            st = append_cut(&m->parts[fl[f].b], &j->parts[fl[f].a].cuts[fl[f].c], name, prof, err);
        }
        mg_csg_free(fl[f].profile);
    }
    free(fl);
    if (st) {
        mg_joint_free(m);
        return st;
    }
    *out = m;
    return MG_OK;
}

/* ------------------------------------------------------------------ dogbone / T-bone */

static mg_vec2 seg_tangent(mg_vertex a, mg_vertex b, bool at_end)
{
    mg_arc arc;
    if (a.bulge != 0 && mg_seg_arc(a, b, &arc)) {
        double ang = arc.a0 + (at_end ? arc.sweep : 0);
        double s = arc.sweep >= 0 ? 1 : -1;
        return (mg_vec2){-sin(ang) * s, cos(ang) * s};
    }
    double dx = b.x - a.x, dy = b.y - a.y, l = hypot(dx, dy);
    return l > 0 ? (mg_vec2){dx / l, dy / l} : (mg_vec2){0, 0};
}

static double seg_len(mg_vertex a, mg_vertex b)
{
    mg_arc arc;
    if (a.bulge != 0 && mg_seg_arc(a, b, &arc))
        return fabs(arc.sweep) * arc.r;
    return hypot(b.x - a.x, b.y - a.y);
}

static mg_csg *disk_leaf(double cx, double cy, double r)
{
    mg_vertex v[2] = {{cx - r, cy, 1}, {cx + r, cy, 1}};
    return mg_csg_new_loop(v, 2);
}

static mg_status bone_model(const mg_joint *j, double radius, bool tbone, mg_joint **out, mg_error *err)
{
    mg_joint *m = mg_joint_clone(j);
    if (!m)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_status st = MG_OK;
    for (size_t i = 0; i < j->nparts && !st; i++)
        for (size_t c = 0; c < j->parts[i].ncuts && !st; c++) {
            const mg_cut *src = &j->parts[i].cuts[c];
            double rc = mg_cut_radius(j, src, radius);
            if (!(rc > 0) || !src->profile)
                continue;
            mg_shape P = {0}, O = {0};
            st = mg_csg_eval(src->profile, &P, err);
            if (!st)
                st = mg_shape_open(&P, rc, &O, err);
            mg_csg *u = NULL;
            double tol = 1e-6 * (1 + rc);
            for (size_t l = 0; l < P.n && !st; l++) {
                const mg_loop *lp = &P.loops[l];
                size_t n = lp->n;
                for (size_t k = 0; k < n && !st; k++) {
                    mg_vertex prev = lp->v[(k + n - 1) % n], cur = lp->v[k], next = lp->v[(k + 1) % n];
                    mg_vec2 tin = seg_tangent(prev, cur, true), tout = seg_tangent(cur, next, false);
                    double cr = tin.x * tout.y - tin.y * tout.x;
                    double dt = tin.x * tout.x + tin.y * tout.y;
                    if (!(cr > 1e-6) && !(cr >= 0 && dt < -1 + 1e-9))
                        continue; /* not a convex corner */
                    mg_vec2 q = {cur.x, cur.y};
                    if (O.n > 0 && mg_shape_sdf(&O, q, NULL) <= tol)
                        continue; /* the opening keeps it */
                    mg_vec2 dir;
                    if (!tbone) {
                        dir = (mg_vec2){-tin.x + tout.x, -tin.y + tout.y};
                    } else {
                        double lin = seg_len(prev, cur), lout = seg_len(cur, next);
                        dir = lin > lout ? (mg_vec2){-tin.x, -tin.y} : tout;
                    }
                    double dl = hypot(dir.x, dir.y);
                    if (!(dl > 1e-12))
                        continue;
                    double cx = cur.x + rc * dir.x / dl, cy = cur.y + rc * dir.y / dl;
                    if (!u) {
                        u = mg_csg_new(MG_CSG_UNION);
                        if (!u) {
                            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                            break;
                        }
                        mg_csg *orig = mg_csg_clone(src->profile);
                        if (!orig || (st = mg_csg_add_kid(u, orig, err)) != MG_OK) {
                            mg_csg_free(orig);
                            if (!st)
                                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                            break;
                        }
                    }
                    mg_csg *d = disk_leaf(cx, cy, rc);
                    if (!d)
                        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                    else if ((st = mg_csg_add_kid(u, d, err)) != MG_OK)
                        mg_csg_free(d);
                }
            }
            mg_shape_free(&P);
            mg_shape_free(&O);
            if (!st && u) {
                mg_cut *dc = &m->parts[i].cuts[c];
                mg_csg_free(dc->profile);
                dc->profile = u;
                u = NULL;
            }
            mg_csg_free(u);
        }
    if (st) {
        mg_joint_free(m);
        return st;
    }
    *out = m;
    return MG_OK;
}

mg_status mg_baseline(const mg_joint *j, mg_method meth, double radius, mg_joint **out,
                      mg_error *err)
{
    *out = NULL;
    switch (meth) {
    case MG_METHOD_DESIGN:
        *out = mg_joint_clone(j);
        return *out ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    case MG_METHOD_MO:
        return mo_model(j, radius, out, err);
    case MG_METHOD_ODF:
        return odf_model(j, radius, out, err);
    case MG_METHOD_DOGBONE:
        return bone_model(j, radius, false, out, err);
    case MG_METHOD_TBONE:
        return bone_model(j, radius, true, out, err);
    }
    return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown method");
}
