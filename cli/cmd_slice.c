/* migumi slice: an SVG cross-section of all parts in a plane. */
#include "cli.h"

#include "migumi/analysis.h"
#include "migumi/render.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const help_slice =
    "usage: migumi slice FILE [-r R] [--state K] (--cut PART/CUT [--at Z] | --plane X,Y,Z NX,NY,NZ)\n"
    "                    [--method design|mo|odf|dogbone|tbone] [--eps E] [--focus] [--samples N]\n"
    "                    [--set NAME=VALUE]... -o OUT.svg\n"
    "\n"
    "Draw the section of every part in a plane: parts filled per colour, overlaps of two\n"
    "parts hatched red, gaps (material of the r = 0 design that no part has now) hatched\n"
    "blue. For cuts parallel to the plane: the design profile dashed, the opened profile\n"
    "(bit radius R) solid and the mill path (bit centre) dotted. Scale bar in mm, legend.\n"
    "With --method M (not design) the parts are those of that baseline (as `migumi check\n"
    "--method M` builds and evaluates them: cuts as written, no further opening) against\n"
    "the design, and the places where a cut of M is not millable (the worst point of each\n"
    "non-millable cut, within max(2 R, 1 mm) of the plane or anywhere along a cut parallel\n"
    "to it) are marked with a red cross and labelled PART/CUT and the deviation.\n"
    "\n"
    "options:\n"
    "  -r R             bit radius in mm (default: the joint's `tool radius`)\n"
    "  --state K        assembly state (default 0 = assembled)\n"
    "  --cut PART/CUT   slice in that cut's plane, drawn in its sketch frame\n"
    "  --at Z           height along the cut normal (default: half the cut depth, -depth/2)\n"
    "  --plane O N      any plane: origin and normal, each as X,Y,Z (frame from the normal\n"
    "                   as for cuts)\n"
    "  --method M       design (default: the file at R, MXG_r), mo, odf, dogbone or tbone\n"
    "  --eps E          millability threshold for the markers in mm (default 0.01)\n"
    "  --focus          with --cut: frame the drawing around the cut's profile\n"
    "  --samples N      contouring samples along the longer side (default 480)\n"
    "  --set NAME=VALUE override a `param` of the file\n"
    "  -o OUT.svg       output file\n"
    "\n"
    "example: migumi slice joints/koshikake-ari-tsugi.mxg --cut female/socket -o socket.svg\n";

static bool parse_vec3(const char *s, mg_vec3 *v)
{
    char buf[256];
    if (strlen(s) >= sizeof buf)
        return false;
    strcpy(buf, s);
    double c[3];
    char *save = NULL, *tok = strtok_r(buf, ",", &save);
    for (int k = 0; k < 3; k++) {
        if (!tok || !cli_parse_double(tok, &c[k]))
            return false;
        tok = strtok_r(NULL, ",", &save);
    }
    if (tok)
        return false;
    *v = (mg_vec3){c[0], c[1], c[2]};
    return true;
}

static size_t count_millable(const mg_mill_report *m)
{
    size_t n = 0;
    for (size_t k = 0; k < m->ncuts; k++)
        n += m->cuts[k].millable;
    return n;
}

int cmd_slice(int argc, char **argv)
{
    const char *cutname = NULL;
    double at = NAN;
    bool have_plane = false, focus = false;
    mg_vec3 po = {0, 0, 0}, pn = {0, 0, 1};
    int samples = 0;
    double eps = 0;
    mg_method method = MG_METHOD_DESIGN;
    cli_solid_opts co = {.radius = NAN};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!strcmp(a, "--cut")) {
            if (!has || !strchr(argv[i + 1], '/'))
                return cli_usage_error("slice", "--cut needs PART/CUT");
            cutname = argv[++i];
        } else if (!strcmp(a, "--at")) {
            if (!has || !cli_parse_double(argv[++i], &at))
                return cli_usage_error("slice", "--at needs a number (mm)");
        } else if (!strcmp(a, "--plane")) {
            if (i + 2 >= argc || !parse_vec3(argv[i + 1], &po) || !parse_vec3(argv[i + 2], &pn))
                return cli_usage_error("slice", "--plane needs ORIGIN NORMAL, each X,Y,Z");
            i += 2;
            have_plane = true;
        } else if (!strcmp(a, "--method")) {
            if (!has || !mg_method_parse(argv[++i], &method))
                return cli_usage_error("slice", "--method needs design, mo, odf, dogbone or tbone");
        } else if (!strcmp(a, "--eps")) {
            if (!has || !cli_parse_double(argv[++i], &eps) || !(eps > 0))
                return cli_usage_error("slice", "--eps needs a positive number (mm)");
        } else if (!strcmp(a, "--focus")) {
            focus = true;
        } else if (!strcmp(a, "--samples")) {
            if (!has || !cli_parse_int(argv[++i], 16, 4000, &samples))
                return cli_usage_error("slice", "--samples needs an integer in [16, 4000]");
        } else {
            int orc = cli_solid_opt("slice", argc, argv, &i, &co, "a file name");
            if (orc != EXIT_OK_)
                return orc;
        }
    }
    int rc = cli_solid_opts_check("slice", &co, "OUT.svg");
    if (rc != EXIT_OK_)
        return rc;
    if (!!cutname == have_plane)
        return cli_usage_error("slice", "give exactly one of --cut PART/CUT and --plane ORIGIN NORMAL");
    if (have_plane && !isnan(at))
        return cli_usage_error("slice", "--at goes with --cut");
    const char *file = co.file, *outp = co.out;
    double radius = co.radius, key = co.key;
    mg_joint *j = NULL;
    rc = cli_load_joint(file, &co.sets, &j);
    if (rc != EXIT_OK_)
        return rc;
    mg_error err;
    mg_error_clear(&err);
    mg_eval *now = NULL, *design = NULL;
    mg_joint *model = NULL; /* the method's baseline (--method, not design) */
    mg_eval *an = NULL;
    mg_mill_report mill = {0};
    mg_slice_marker *marks = NULL;
    char **labels = NULL;
    size_t nmarks = 0;
    double mradius = 0;
    mg_buf svg = {0};
    char title[600];
    mg_status st = MG_OK;
    if (!cli_has_state(j, key)) {
        mg_joint_free(j);
        return cli_usage_error("slice", "the joint has no state %g", key);
    }
    if (method == MG_METHOD_DESIGN) {
        st = mg_eval_new(j, radius, MG_CUTS_OPENED, key, &now, &err);
    } else {
        /* as `migumi check --method M`: the baseline at R, its cuts milled as written */
        double rb = isnan(radius) ? j->tool_radius : radius;
        st = mg_baseline(j, method, rb, &model, &err);
        if (st == MG_OK)
            st = mg_eval_new(model, 0, MG_CUTS_DESIGN, key, &now, &err);
        if (st == MG_OK)
            st = mg_eval_new(model, isnan(radius) ? NAN : rb, MG_CUTS_AS_WRITTEN, 0, &an, &err);
        if (st == MG_OK)
            st = mg_millability(an, NAN, eps, &mill, &err);
        mradius = rb;
    }
    if (st == MG_OK)
        st = mg_eval_new(j, 0, MG_CUTS_DESIGN, key, &design, &err);
    mg_slice_opts so = {.cut_part = -1, .cut = -1, .samples = samples, .title = title, .focus = focus};
    if (method != MG_METHOD_DESIGN) {
        so.method = mg_method_name(method);
        so.method_radius = mradius;
    }
    if (st == MG_OK && cutname) {
        char pname[256];
        const char *slash = strchr(cutname, '/');
        size_t pl = (size_t)(slash - cutname);
        if (pl >= sizeof pname)
            pl = sizeof pname - 1;
        memcpy(pname, cutname, pl);
        pname[pl] = '\0';
        long pi = mg_joint_find_part(j, pname);
        long ci = -1;
        if (pi >= 0)
            for (size_t c = 0; c < j->parts[pi].ncuts; c++)
                if (!strcmp(j->parts[pi].cuts[c].name, slash + 1))
                    ci = (long)c;
        if (pi < 0 || ci < 0) {
            fprintf(stderr, "migumi slice: %s has no cut '%s'\n", file, cutname);
            rc = EXIT_BADINPUT;
        } else {
            const mg_eval_part *sp = &now->parts[pi];
            const mg_prism *sc = &sp->cuts[ci];
            double z = isnan(at) ? 0.5 * sc->zlo : at;
            mg_frame f = sc->frame;
            f.origin = (mg_vec3){f.origin.x + z * f.n.x, f.origin.y + z * f.n.y, f.origin.z + z * f.n.z};
            /* to world (part placement) */
            mg_vec3 o = mg_xform_apply(&sp->place, f.origin);
            mg_vec3 ends[3] = {f.u, f.v, f.n};
            mg_vec3 *dst[3] = {&f.u, &f.v, &f.n};
            for (int k = 0; k < 3; k++) {
                mg_vec3 e = {f.origin.x + ends[k].x, f.origin.y + ends[k].y, f.origin.z + ends[k].z};
                mg_vec3 w = mg_xform_apply(&sp->place, e);
                *dst[k] = (mg_vec3){w.x - o.x, w.y - o.y, w.z - o.z};
            }
            f.origin = o;
            so.plane = f;
            so.cut_part = pi;
            so.cut = ci;
            snprintf(title, sizeof title, "%s: section in the plane of %s at z = %g mm, %s%s r = %g mm",
                     j->meta.name ? j->meta.name : file, cutname, z, so.method ? so.method : "",
                     so.method ? "," : "", so.method ? mradius : now->radius);
        }
    } else if (st == MG_OK) {
        st = mg_frame_from_normal(po, pn, &so.plane, &err);
        snprintf(title, sizeof title, "%s: section through (%g, %g, %g) normal (%g, %g, %g), %s%s r = %g mm",
                 j->meta.name ? j->meta.name : file, po.x, po.y, po.z, pn.x, pn.y, pn.z,
                 so.method ? so.method : "", so.method ? "," : "", so.method ? mradius : now->radius);
    }
    /* the non-millable places of the method near the plane */
    if (st == MG_OK && rc == EXIT_OK_ && mill.ncuts > 0) {
        marks = calloc(mill.ncuts, sizeof *marks);
        labels = calloc(mill.ncuts, sizeof *labels);
        if (!marks || !labels)
            st = mg_fail(&err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        const mg_frame *pl = &so.plane;
        for (size_t k = 0; k < mill.ncuts && st == MG_OK; k++) {
            const mg_cut_mill *cm = &mill.cuts[k];
            if (cm->millable || cm->part >= now->nparts || cm->cut >= now->parts[cm->part].ncuts)
                continue;
            const mg_eval_part *sp = &now->parts[cm->part];
            const mg_prism *sc = &sp->cuts[cm->cut];
            /* `where` is in the part's assembled frame: place it in the state drawn */
            mg_vec3 w = mg_xform_apply(&sp->place, cm->where);
            mg_vec3 o0 = mg_xform_apply(&sp->place, sc->frame.origin);
            mg_vec3 o1 = mg_xform_apply(&sp->place, (mg_vec3){sc->frame.origin.x + sc->frame.n.x,
                                                               sc->frame.origin.y + sc->frame.n.y,
                                                               sc->frame.origin.z + sc->frame.n.z});
            mg_vec3 nw = {o1.x - o0.x, o1.y - o0.y, o1.z - o0.z};
            double cosang = nw.x * pl->n.x + nw.y * pl->n.y + nw.z * pl->n.z;
            mg_vec3 d = {w.x - pl->origin.x, w.y - pl->origin.y, w.z - pl->origin.z};
            double dist = d.x * pl->n.x + d.y * pl->n.y + d.z * pl->n.z;
            bool near;
            if (fabs(fabs(cosang) - 1) <= 1e-9) {
                /* a cut parallel to the plane leaves the same residual in every slice of
                 * its column: shown where the plane crosses that column */
                mg_vec3 dp = {pl->origin.x - o0.x, pl->origin.y - o0.y, pl->origin.z - o0.z};
                double zc = dp.x * nw.x + dp.y * nw.y + dp.z * nw.z;
                near = zc >= sc->zlo - 1e-9;
            } else {
                near = fabs(dist) <= fmax(2 * cm->radius, 1.0);
            }
            if (!near)
                continue;
            char lab[300];
            snprintf(lab, sizeof lab, "%s/%s: %.2f mm", sp->src->name ? sp->src->name : "?",
                     sp->src->cuts[cm->cut].name ? sp->src->cuts[cm->cut].name : "?", cm->max_deviation);
            labels[nmarks] = mg_strdup(lab);
            if (!labels[nmarks]) {
                st = mg_fail(&err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                break;
            }
            marks[nmarks].world = (mg_vec3){w.x - dist * pl->n.x, w.y - dist * pl->n.y, w.z - dist * pl->n.z};
            marks[nmarks].label = labels[nmarks];
            nmarks++;
        }
        so.markers = marks;
        so.nmarkers = nmarks;
    }
    if (st == MG_OK && rc == EXIT_OK_) {
        mg_slice_stats stats;
        st = mg_slice_svg_stats(now, design, &so, &svg, &stats, &err);
        if (st == MG_OK)
            st = mg_write_file_atomic(outp, svg.data, svg.len, &err);
        if (st == MG_OK && so.method)
            printf("%s  method %s  overlap %.3f mm^2  gap %.3f mm^2  non-millable %zu of %zu cuts, %zu marked\n",
                   outp, so.method, stats.overlap_area, stats.gap_area, mill.ncuts - count_millable(&mill),
                   mill.ncuts, nmarks);
        else if (st == MG_OK)
            printf("%s  overlap %.3f mm^2  gap %.3f mm^2\n", outp, stats.overlap_area, stats.gap_area);
    }
    if (st != MG_OK)
        rc = cli_report(&err);
    mg_buf_free(&svg);
    for (size_t k = 0; k < nmarks; k++)
        free(labels[k]);
    free(labels);
    free(marks);
    mg_mill_report_free(&mill);
    mg_eval_free(an);
    mg_joint_free(model);
    mg_eval_free(now);
    mg_eval_free(design);
    mg_joint_free(j);
    return rc;
}
