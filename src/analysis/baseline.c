/* Baselines: MO (opening only), ODF (opening and diff-flip), dogbone and T-bone corner
 * relief. Each builds a new joint model whose cuts are evaluated with MG_CUTS_AS_WRITTEN. */
#include "an_internal.h"

#include <math.h>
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
    memcpy(c->bits, j->bits, sizeof c->bits);
    c->nbits = j->nbits;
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
            d->allow_end_grain = s->allow_end_grain;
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

/* An extra cut like proto (frame, depth; the joint's radius) with another profile. */
static mg_status append_cut(mg_part *p, const mg_cut *proto, const char *name, mg_csg *profile, mg_error *err)
{
    return mg_part_add_cut(p, &proto->frame, proto->depth, NAN, name, profile, err);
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
                mg_status st = mg_cut_wrap_open(cut, rc, err);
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
    double zlo, ztop;/* where a's residual material is along the cut (a's cut frame): the
                      * original cut's range in a's stock, shrunk to the residual */
    long up, down;   /* samples of b's (MO) material beyond that range: above / below */
} flip;

/* Material of part b (MO) in the column of component K above ztop (up) and below zlo
 * (down), counted at the interior samples q of K at 6 heights across b's extent on each
 * side: what an extra cut from the original side (unbounded above) or from the opposite
 * side (unbounded below) would remove of b beyond the range where a's residual is. */
static void beyond_range(const mg_eval_part *pb, const mg_frame *f, const mg_vec2 *q, size_t nq, double zlo,
                         double ztop, double btop, double bbot, long *up, long *down)
{
    for (size_t s = 0; s < nq; s++)
        for (int zk = 0; zk < 6; zk++) {
            if (btop > ztop) {
                double z = ztop + (btop - ztop) * (zk + 0.5) / 6;
                if (mg_eval_part_contains_local(pb, mg_frame_to_world(f, q[s].x, q[s].y, z)))
                    (*up)++;
            }
            if (bbot < zlo) {
                double z = bbot + (zlo - bbot) * (zk + 0.5) / 6;
                if (mg_eval_part_contains_local(pb, mg_frame_to_world(f, q[s].x, q[s].y, z)))
                    (*down)++;
            }
        }
}

/* The extra cut of a flip: R over [zlo, ztop] of a's cut frame. A cut removes a prism
 * unbounded toward its tool, so one of the two ends stays open: from the original side
 * (same frame and depth, or the floor raised to zlo where a's residual starts above the
 * original floor: unbounded above ztop) unless b (as MO mills it) has material above ztop
 * in the column and less below zlo, then from the opposite side (frame at ztop with
 * normal -n, depth 0: unbounded below zlo, the profile mirrored into that frame). */
static mg_status flip_cut(mg_part *pb, const mg_cut *proto, const flip *fl, const char *name, mg_csg *prof,
                          mg_error *err)
{
    const mg_frame *f = &proto->frame;
    if (fl->up == 0 || fl->down >= fl->up) {
        if (!(fl->zlo > -proto->depth + 1e-9))
            return append_cut(pb, proto, name, prof, err);
        /* a's residual starts above the original floor: floor raised to zlo */
        mg_cut proto1 = *proto;
        proto1.frame.origin = mg_frame_to_world(f, 0, 0, fl->zlo);
        proto1.depth = 0;
        return append_cut(pb, &proto1, name, prof, err);
    }
    mg_vec3 o2 = {f->origin.x + fl->ztop * f->n.x, f->origin.y + fl->ztop * f->n.y, f->origin.z + fl->ztop * f->n.z};
    mg_frame f2;
    mg_status st = mg_frame_from_normal(o2, (mg_vec3){-f->n.x, -f->n.y, -f->n.z}, &f2, err);
    if (st) {
        mg_csg_free(prof);
        return st;
    }
    /* (x, y) in the original frame -> the same world column in f2: a reflection */
    double A[2][2] = {{mg_v3_dot(f->u, f2.u), mg_v3_dot(f->v, f2.u)}, {mg_v3_dot(f->u, f2.v), mg_v3_dot(f->v, f2.v)}};
    st = mg_csg_transform(prof, A, (mg_vec2){0, 0}, err);
    if (st) {
        mg_csg_free(prof);
        return st;
    }
    mg_cut proto2 = *proto;
    proto2.frame = f2;
    proto2.depth = 0;
    return append_cut(pb, &proto2, name, prof, err);
}

/* Limit the residual R of cut c of part a (MO, in am) to where MO part a has material:
 * cuts of a from other directions (or opposite ones that stop inside the stock) may
 * empty part of R at every
 * height, or R at some heights, and flipping that would only cut b (a gap).
 * The range [zlo, ztop] is split at the floors of a's cuts parallel to this
 * one (between them a's section is constant when every cut is parallel) and
 * into pieces of at most 1/8 of it; a's exact section at each piece's middle
 * decides whether the piece holds residual material. R keeps the union of
 * those sections, and [zlo, ztop] shrinks to the breakpoint intervals that
 * hold some. */
static mg_status residual_range(const mg_eval *am, size_t a, size_t c, mg_shape *R, double *zlo, double *ztop,
                                mg_error *err)
{
    const mg_eval_part *pa = &am->parts[a];
    const mg_prism *po = &pa->cuts[c];
    mg_status st = MG_OK;
    double hs[40];
    size_t nh = 0;
    hs[nh++] = *zlo;
    hs[nh++] = *ztop;
    for (size_t d = 0; d < pa->ncuts && nh < 40; d++) {
        const mg_prism *q = &pa->cuts[d];
        if (d == c || fabs(fabs(mg_v3_dot(q->frame.n, po->frame.n)) - 1) > 1e-9)
            continue;
        mg_vec3 fw = mg_frame_to_world(&q->frame, 0, 0, q->zlo);
        double zf = mg_v3_dot(mg_v3_sub(fw, po->frame.origin), po->frame.n);
        if (zf > *zlo + 1e-9 && zf < *ztop - 1e-9)
            hs[nh++] = zf;
    }
    qsort(hs, nh, sizeof *hs, mg_cmp_double);
    double lo2 = INFINITY, hi2 = -INFINITY, piece = (*ztop - *zlo) / 8;
    mg_shape U = {0};
    for (size_t i = 0; i + 1 < nh && !st; i++) {
        if (!(hs[i + 1] - hs[i] > 1e-9))
            continue;
        int np = (int)ceil((hs[i + 1] - hs[i]) / piece - 1e-9);
        np = np < 1 ? 1 : np;
        for (int k = 0; k < np && !st; k++) {
            double zm = hs[i] + (hs[i + 1] - hs[i]) * (k + 0.5) / np;
            mg_frame pz = po->frame;
            pz.origin = mg_frame_to_world(&po->frame, 0, 0, zm);
            mg_shape sec = {0}, in = {0};
            st = mg_eval_part_section(&am->parts[a], &pz, 0, &sec, err);
            if (!st)
                st = an_bool(&sec, R, MG_BOOL_INTERSECTION, &in, err);
            if (!st && mg_shape_area(&in) > 1e-9) {
                /* the range ends only at breakpoints: exact where the cuts are
                 * parallel, conservative (whole interval) otherwise */
                lo2 = fmin(lo2, hs[i]);
                hi2 = fmax(hi2, hs[i + 1]);
                st = an_bool_acc(&U, &sec, MG_BOOL_UNION, err);
            }
            mg_shape_free(&sec);
            mg_shape_free(&in);
        }
    }
    if (!st)
        st = an_bool_acc(R, &U, MG_BOOL_INTERSECTION, err);
    mg_shape_free(&U);
    if (hi2 > lo2) {
        *zlo = lo2;
        *ztop = hi2;
    }
    return st;
}

static mg_status odf_model(const mg_joint *j, double radius, mg_joint **out, mg_error *err)
{
    mg_joint *m = NULL;
    mg_status st = mo_model(j, radius, &m, err);
    if (st)
        return st;
    mg_eval *am = NULL, *ad = NULL;
    flip *fl = NULL;
    size_t nfl = 0, capfl = 0;
    st = mg_eval_new(m, radius, MG_CUTS_AS_WRITTEN, 0, &am, err);
    if (!st)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &ad, err);
    for (size_t a = 0; a < j->nparts && !st; a++) {
        const mg_eval_part *pa = &am->parts[a];
        for (size_t c = 0; c < pa->ncuts && !st; c++) {
            const mg_prism *po = &pa->cuts[c], *pd = &ad->parts[a].cuts[c];
            double rc = mg_cut_radius(j, &j->parts[a].cuts[c], radius);
            if (!(rc > 0))
                continue;
            /* the residual: what the opened cut leaves of the profile, limited to where
             * part a has material in every slice (inside its stock's projection, outside
             * the other cuts that remove whole columns there) */
            mg_shape R = {0}, R0 = {0}, sp = {0}, cover = {0};
            double ztop = 0, zbot = 0;
            st = mg_eval_stock_projection(pa, &po->frame, &sp, &ztop, &zbot, err);
            double zlo = fmax(po->zlo, zbot);
            if (!st)
                st = an_bool(&pd->shape, &po->shape, MG_BOOL_DIFFERENCE, &R0, err);
            if (!st)
                st = an_bool(&R0, &sp, MG_BOOL_INTERSECTION, &R, err);
            if (!st)
                st = an_cover_cuts(pa, c, ztop, &cover, err);
            if (!st && cover.n)
                st = an_bool_acc(&R, &cover, MG_BOOL_DIFFERENCE, err);
            /* ... and to where MO part a has material (residual_range) */
            if (!st && R.n && ztop > zlo)
                st = residual_range(am, a, c, &R, &zlo, &ztop, err);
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
                mg_vec2 *qs = calloc(ns ? ns : 1, sizeof *qs);
                size_t nq = 0;
                if ((!hit || !qs) && !st)
                    st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                for (size_t s = 0; s < ns && !st; s++) {
                    mg_vec2 q = {sm[s].p.x - eta * sm[s].normal.x, sm[s].p.y - eta * sm[s].normal.y};
                    if (!mg_shape_contains(K, q))
                        continue;
                    qs[nq++] = q;
                    for (int zk = 0; zk < 5; zk++) {
                        double z = zlo + (ztop - zlo) * (zk + 0.5) / 5;
                        mg_vec3 w = mg_frame_to_world(&po->frame, q.x, q.y, z);
                        if (!mg_eval_part_contains_local(pa, w))
                            continue;
                        for (size_t b = 0; b < j->nparts; b++)
                            if (b != a && !hit[b] && mg_eval_part_contains_local(&ad->parts[b], w))
                                hit[b] = true;
                    }
                }
                free(sm);
                for (size_t b = 0; b < j->nparts && !st && hit; b++) {
                    if (!hit[b])
                        continue;
                    mg_csg *leaf = mg_shape_to_csg(K);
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
                        fl[nfl] = (flip){a, c, b, mg_csg_new(MG_CSG_UNION), zlo, ztop, 0, 0};
                        if (!fl[nfl].profile) {
                            mg_csg_free(leaf);
                            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                            break;
                        }
                        nfl++;
                    }
                    st = mg_csg_add_kid(fl[f].profile, leaf, err);
                    if (st) {
                        mg_csg_free(leaf);
                        break;
                    }
                    /* b's material beyond the range, in this component's column: b as
                     * milled by MO, whose own residuals stay (they are flipped into a) */
                    double btop = 0, bbot = 0;
                    mg_stock_extent(&(&am->parts[b])->src->stock, &po->frame, &btop, &bbot);
                    beyond_range(&am->parts[b], &po->frame, qs, nq, zlo, ztop, btop, bbot, &fl[f].up, &fl[f].down);
                }
                free(hit);
                free(qs);
            }
            for (size_t k = 0; k < ncomp; k++)
                mg_shape_free(&comp[k]);
            free(comp);
        }
    }
    mg_eval_free(am);
    mg_eval_free(ad);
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
            mg_part_unique_cut_name(&m->parts[fl[f].b], base, name, sizeof name);
            st = flip_cut(&m->parts[fl[f].b], &j->parts[fl[f].a].cuts[fl[f].c], &fl[f], name, prof, err);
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
    mg_status st;
    switch (meth) {
    case MG_METHOD_DESIGN:
        *out = mg_joint_clone(j);
        return *out ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    case MG_METHOD_MO:
        st = mo_model(j, radius, out, err);
        break;
    case MG_METHOD_ODF:
        st = odf_model(j, radius, out, err);
        break;
    case MG_METHOD_DOGBONE:
        st = bone_model(j, radius, false, out, err);
        break;
    case MG_METHOD_TBONE:
        st = bone_model(j, radius, true, out, err);
        break;
    default:
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown method");
    }
    /* the baseline is made for this bit: a file written from it names that radius */
    if (st == MG_OK && *out && isfinite(radius) && radius > 0.0)
        (*out)->tool_radius = radius;
    return st;
}
