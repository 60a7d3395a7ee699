/* cam jobs: the programs of the setups, the setup sheet (Markdown and HTML with inline
 * pictures) and the files of a job directory. */
#include "cam_internal.h"
#include "migumi/render.h"
#include "migumi/solid.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Letters, digits, '-', '_' and '.' kept; anything else '_'. */
static void safe_name(const char *s, char *buf, size_t cap)
{
    size_t k = 0;
    for (; s && *s && k + 1 < cap; s++) {
        char c = *s;
        bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                  c == '_' || c == '.';
        buf[k++] = ok ? c : '_';
    }
    buf[k] = '\0';
}

static const mg_part *setup_part(const mg_cam_job *j, const mg_cam_setup *s)
{
    return &j->eval->joint->parts[s->part];
}

void mg_cam_setup_stem(const mg_cam_job *j, const mg_cam_setup *s, char *buf, size_t cap)
{
    char name[200];
    safe_name(setup_part(j, s)->name, name, sizeof name);
    snprintf(buf, cap, "%s-%d-%s", name, s->number, s->direction);
}

static int part_setups(const mg_cam_job *j, size_t part)
{
    int n = 0;
    for (size_t i = 0; i < j->nsetups; i++)
        n += j->setups[i].part == part;
    return n;
}

static void fmt_time(double s, char *buf, size_t cap)
{
    long t = lround(s);
    if (t >= 3600)
        snprintf(buf, cap, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else
        snprintf(buf, cap, "%ld:%02ld", t / 60, t % 60);
}

static void tool_words(const mg_cam_tool *t, char *buf, size_t cap)
{
    snprintf(buf, cap,
             "tool %s: flat end mill, diameter %.3f mm, flute length %.2f mm, %d flutes, %.0f rpm, feed %.0f mm/min, "
             "plunge %.0f mm/min, step-down %.3f mm, step-over %.0f%%, finish allowance %.3f mm",
             t->name, t->diameter, t->flute_length, t->flutes, t->rpm, t->feed, t->plunge_feed, t->stepdown,
             100 * t->stepover, t->finish_allowance);
}

static const char *cut_op(const mg_cam_cut *c) { return c->through ? "through-cut" : "pocket"; }

mg_status mg_cam_setup_program(const mg_cam_job *j, const mg_cam_setup *s, mg_buf *out, mg_error *err)
{
    const mg_cam_opts *o = &j->opts;
    const mg_part *p = setup_part(j, s);
    const char *jname = j->eval->joint->meta.name ? j->eval->joint->meta.name : "joint";
    size_t nc = 6 + s->ncuts;
    char **lines = calloc(nc, sizeof *lines);
    if (!lines)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    char buf[1024];
    size_t k = 0;
    snprintf(buf, sizeof buf, "migumi %s cam: %s, part %s, setup %d of %d", mg_version(), jname, p->name, s->number,
             part_setups(j, s->part));
    lines[k++] = mg_strdup(buf);
    snprintf(buf, sizeof buf, "orientation: %s", s->orientation);
    lines[k++] = mg_strdup(buf);
    snprintf(buf, sizeof buf, "work zero: %s", s->zero);
    lines[k++] = mg_strdup(buf);
    tool_words(&o->tool, buf, sizeof buf);
    lines[k++] = mg_strdup(buf);
    for (size_t c = 0; c < s->ncuts; c++) {
        const mg_cam_cut *cc = &s->cuts[c];
        snprintf(buf, sizeof buf, "cut %s: %s, depth %.4f mm from Z0 (floor Z%.4f)%s", cc->name, cut_op(cc),
                 -cc->zfloor, cc->zfloor, cc->through ? ", past the far face by the through allowance" : "");
        lines[k++] = mg_strdup(buf);
    }
    snprintf(buf, sizeof buf, "post %s; mm; %s; safe height Z%.4f; estimated %.0f s", mg_cam_post_name(o->post),
             o->conventional ? "conventional" : "climb", o->safe_height, s->time_s);
    lines[k++] = mg_strdup(buf);
    mg_status st = MG_OK;
    for (size_t i = 0; i < k; i++)
        if (!lines[i])
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_cam_frame_info fi = {.part = p->name, .setup = s->number, .frame = s->frame, .radius = o->tool.diameter / 2};
    if (st == MG_OK)
        st = mg_cam_post_write(o->post, &fi, (const char *const *)lines, k, &o->tool, &s->path, o->safe_height, out,
                               err);
    for (size_t i = 0; i < k; i++)
        free(lines[i]);
    free(lines);
    return st;
}

/* ---- setup sheet ---- */

static double part_time(const mg_cam_job *j, size_t part)
{
    double t = 0;
    for (size_t i = 0; i < j->nsetups; i++)
        if (j->setups[i].part == part)
            t += j->setups[i].time_s;
    return t;
}

static void stock_size(const mg_cam_setup *s, double *w, double *h)
{
    mg_bbox2 b = mg_shape_bbox(&s->stock);
    *w = b.maxx - b.minx;
    *h = b.maxy - b.miny;
}

static void setup_layers(const mg_cam_setup *s, const mg_cam_cut *only, mg_cam_layer *ly, size_t *n)
{
    size_t k = 0;
    ly[k++] = (mg_cam_layer){"STOCK", &s->stock, "#777", 8};
    for (size_t c = 0; c < s->ncuts; c++) {
        if (only && only != &s->cuts[c])
            continue;
        ly[k++] = (mg_cam_layer){"PROFILE", &s->cuts[c].removed, "#000", 7};
        ly[k++] = (mg_cam_layer){"MILLPATH", &s->cuts[c].centres, "#06c", 5};
    }
    *n = k;
}

void mg_cam_sheet_md(const mg_cam_job *j, mg_buf *out)
{
    const mg_cam_opts *o = &j->opts;
    const mg_joint *jt = j->eval->joint;
    char tw[512], t1[32];
    tool_words(&o->tool, tw, sizeof tw);
    mg_buf_printf(out, "# Setup sheet: %s\n\n", jt->meta.name ? jt->meta.name : "joint");
    mg_buf_printf(out, "- %s\n- post %s, %s milling, safe height %.1f mm above Z0, through-cuts %.2f mm past the "
                       "far face\n- times: path length over the feeds, rapids at %.0f mm/min\n"
                       "- machine frame: X, Y in the setup plane, Z along the tool (out of the stock); each program's "
                       "`(migumi-setup ...)` line maps it into the part frame (docs/cam.md)\n\n",
                  tw, mg_cam_post_name(o->post), o->conventional ? "conventional" : "climb", o->safe_height,
                  o->through_allowance, o->rapid_rate);
    for (size_t pi = 0; pi < jt->nparts; pi++) {
        if (part_setups(j, pi) == 0)
            continue;
        fmt_time(part_time(j, pi), t1, sizeof t1);
        mg_buf_printf(out, "## Part %s (%d setup%s, %s)\n\n", jt->parts[pi].name, part_setups(j, pi), part_setups(j, pi) == 1 ? "" : "s", t1);
        for (size_t i = 0; i < j->nsetups; i++) {
            const mg_cam_setup *s = &j->setups[i];
            if (s->part != pi)
                continue;
            char stem[256];
            mg_cam_setup_stem(j, s, stem, sizeof stem);
            double w, h;
            stock_size(s, &w, &h);
            fmt_time(s->time_s, t1, sizeof t1);
            mg_buf_printf(out, "### Setup %d: `%s.%s` (%s)\n\n", s->number, stem, mg_cam_post_ext(o->post), t1);
            mg_buf_printf(out, "- orientation: %s\n- work zero: %s\n- tool direction in the part frame: (%.4f, %.4f, "
                               "%.4f)\n- stock in the machine plane: %.2f x %.2f mm, %.2f mm thick along the tool\n",
                          s->orientation, s->zero, s->frame.n.x, s->frame.n.y, s->frame.n.z, w, h, -s->zbot);
            if (s->on_milled_face)
                mg_buf_printf(out, "- **the part sits on a milled face: shim or support it**\n");
            mg_buf_printf(out, "\n| operation | cut | depth from Z0 (mm) | floor | levels | rings | est. time |\n"
                               "|---|---|---:|---:|---:|---:|---:|\n");
            for (size_t c = 0; c < s->ncuts; c++) {
                const mg_cam_cut *cc = &s->cuts[c];
                fmt_time(cc->stats.time_s, t1, sizeof t1);
                mg_buf_printf(out, "| %s | %s | %.3f | Z%.4f | %d | %d | %s |\n", cut_op(cc), cc->name, -cc->zfloor,
                              cc->zfloor, cc->stats.levels, cc->stats.rings, t1);
            }
            if (o->pictures)
                mg_buf_printf(out, "\n![part %s, setup %d: machine +Z up, the zero a cube, the tool direction a post](%s.png)\n",
                              jt->parts[pi].name, s->number, stem);
            mg_buf_printf(out, "\nPlan from the tool: `%s.svg` (stock grey, profiles black, mill paths blue, zero red).\n\n", stem);
        }
    }
    double total = 0;
    mg_buf_printf(out, "## Totals\n\n| part | setups | est. time |\n|---|---:|---:|\n");
    for (size_t pi = 0; pi < jt->nparts; pi++) {
        if (part_setups(j, pi) == 0)
            continue;
        fmt_time(part_time(j, pi), t1, sizeof t1);
        total += part_time(j, pi);
        mg_buf_printf(out, "| %s | %d | %s |\n", jt->parts[pi].name, part_setups(j, pi), t1);
    }
    fmt_time(total, t1, sizeof t1);
    mg_buf_printf(out, "| **joint** | %zu | %s |\n", j->nsetups, t1);
    if (j->warnings.count) {
        mg_buf_printf(out, "\n## Warnings\n\n");
        for (size_t i = 0; i < j->warnings.count; i++)
            mg_buf_printf(out, "- %s\n", j->warnings.items[i]);
    }
}

/* The Markdown sheet as HTML (headings, lists, tables, code) with each setup's picture
 * inline after its heading. */
void mg_cam_sheet_html(const mg_cam_job *j, mg_buf *out)
{
    mg_buf md = {0};
    mg_cam_sheet_md(j, &md);
    mg_buf_append(&md, "", 1);
    mg_buf_printf(out, "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>setup sheet</title>"
                       "<style>body{font-family:sans-serif;max-width:60em}table{border-collapse:collapse}"
                       "td,th{border:1px solid #aaa;padding:2px 6px}svg{max-width:100%%;height:auto;"
                       "border:1px solid #ddd}</style></head><body>\n");
    size_t setup = 0;
    bool in_list = false, in_table = false;
    char *save = NULL;
    for (char *line = md.failed ? NULL : strtok_r(md.data, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        bool li = line[0] == '-' && line[1] == ' ', row = line[0] == '|';
        if (in_list && !li)
            mg_buf_printf(out, "</ul>\n");
        if (in_table && !row)
            mg_buf_printf(out, "</table>\n");
        if (li && !in_list)
            mg_buf_printf(out, "<ul>\n");
        if (row && !in_table)
            mg_buf_printf(out, "<table>\n");
        in_list = li;
        in_table = row;
        if (row) {
            if (strstr(line, "|---"))
                continue;
            mg_buf_printf(out, "<tr>");
            char *cs = NULL;
            for (char *cell = strtok_r(line, "|", &cs); cell; cell = strtok_r(NULL, "|", &cs)) {
                mg_buf_printf(out, "<td>");
                cam_xml_escape(out, cell);
                mg_buf_printf(out, "</td>");
            }
            mg_buf_printf(out, "</tr>\n");
            continue;
        }
        if (line[0] == '!' && line[1] == '[') { /* ![alt](src) */
            char *mid = strstr(line, "](");
            char *end = mid ? strrchr(mid, ')') : NULL;
            if (mid && end) {
                *mid = *end = '\0';
                mg_buf_printf(out, "<p><img src=\"");
                cam_xml_escape(out, mid + 2);
                mg_buf_printf(out, "\" alt=\"");
                cam_xml_escape(out, line + 2);
                mg_buf_printf(out, "\"></p>\n");
            }
            continue;
        }
        int level = 0;
        while (line[level] == '#')
            level++;
        const char *text = line + level + (level ? 1 : 0) + (li ? 2 : 0);
        mg_buf_printf(out, level ? "<h%d>" : (li ? "<li>" : "<p>"), level);
        cam_xml_escape(out, text);
        mg_buf_printf(out, level ? "</h%d>\n" : (li ? "</li>\n" : "</p>\n"), level);
        if (level == 3 && setup < j->nsetups) {
            /* Setups appear in the sheet in part order: find the next one. */
            const mg_cam_setup *s = NULL;
            size_t seen = 0;
            for (size_t pi = 0; !s && pi < j->eval->joint->nparts; pi++)
                for (size_t i = 0; !s && i < j->nsetups; i++)
                    if (j->setups[i].part == pi && seen++ == setup)
                        s = &j->setups[i];
            setup++;
            mg_cam_layer ly[64];
            size_t n;
            if (s && 1 + 2 * s->ncuts <= 64) {
                setup_layers(s, NULL, ly, &n);
                mg_buf svg = {0};
                mg_cam_svg(ly, n, NULL, &svg);
                mg_buf_append(&svg, "", 1);
                const char *body = svg.failed ? NULL : strstr(svg.data, "<svg");
                if (body)
                    mg_buf_printf(out, "<p>View from the tool (machine +Z out of the page); red: the work zero "
                                       "X0 Y0.</p>\n%s",
                                  body);
                mg_buf_free(&svg);
            }
        }
    }
    if (in_list)
        mg_buf_printf(out, "</ul>\n");
    if (in_table)
        mg_buf_printf(out, "</table>\n");
    mg_buf_printf(out, "</body></html>\n");
    mg_buf_free(&md);
}

static mg_status write_buf(const char *dir, const char *name, mg_buf *b, mg_error *err)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    mg_status st = b->failed ? mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory")
                             : mg_write_file_atomic(path, b->data, b->len, err);
    mg_buf_free(b);
    return st;
}

/* DIR/<stem>.png of every setup, the part meshed once. */
static mg_status write_pictures(const mg_cam_job *j, const char *dir, mg_error *err)
{
    mg_status st = MG_OK;
    char stem[256], path[1024];
    for (size_t pi = 0; st == MG_OK && pi < j->eval->nparts; pi++) {
        if (part_setups(j, pi) == 0)
            continue;
        mg_mesh mesh;
        st = mg_cam_part_mesh(j, pi, &mesh, err);
        for (size_t i = 0; st == MG_OK && i < j->nsetups; i++) {
            if (j->setups[i].part != pi)
                continue;
            mg_image im = {0};
            st = mg_cam_setup_picture(j, &j->setups[i], &mesh, 480, &im, err);
            mg_cam_setup_stem(j, &j->setups[i], stem, sizeof stem);
            snprintf(path, sizeof path, "%s/%s.png", dir, stem);
            if (st == MG_OK)
                st = mg_image_write_png(&im, path, err);
            mg_image_free(&im);
        }
        mg_mesh_free(&mesh);
    }
    return st;
}

mg_status mg_cam_write_dir(const mg_cam_job *j, const char *dir, mg_error *err)
{
    mg_status st = j->opts.pictures ? write_pictures(j, dir, err) : MG_OK;
    char stem[256], name[512], cname[200];
    for (size_t i = 0; st == MG_OK && i < j->nsetups; i++) {
        const mg_cam_setup *s = &j->setups[i];
        mg_cam_setup_stem(j, s, stem, sizeof stem);
        mg_buf b = {0};
        st = mg_cam_setup_program(j, s, &b, err);
        snprintf(name, sizeof name, "%s.%s", stem, mg_cam_post_ext(j->opts.post));
        if (st == MG_OK)
            st = write_buf(dir, name, &b, err);
        else
            mg_buf_free(&b);
        mg_cam_layer ly[64];
        size_t n;
        if (st == MG_OK && 1 + 2 * s->ncuts <= 64) {
            setup_layers(s, NULL, ly, &n);
            mg_cam_svg(ly, n, stem, &b);
            snprintf(name, sizeof name, "%s.svg", stem);
            st = write_buf(dir, name, &b, err);
        }
        for (size_t c = 0; st == MG_OK && c < s->ncuts; c++) {
            setup_layers(s, &s->cuts[c], ly, &n);
            safe_name(s->cuts[c].name, cname, sizeof cname);
            mg_cam_dxf(ly, n, &b);
            snprintf(name, sizeof name, "%s-%s.dxf", stem, cname);
            st = write_buf(dir, name, &b, err);
            if (st != MG_OK)
                break;
            mg_cam_svg(ly, n, s->cuts[c].name, &b);
            snprintf(name, sizeof name, "%s-%s.svg", stem, cname);
            st = write_buf(dir, name, &b, err);
        }
    }
    mg_buf b = {0};
    if (st == MG_OK) {
        mg_cam_sheet_md(j, &b);
        st = write_buf(dir, "setups.md", &b, err);
    }
    if (st == MG_OK) {
        mg_cam_sheet_html(j, &b);
        st = write_buf(dir, "setups.html", &b, err);
    }
    return st;
}
