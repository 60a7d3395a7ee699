/* migumi geom — the exact 2D kernel on JSON shapes: info, open, close, erode, dilate,
 * offset, mill-path and booleans, with optional SVG drawing. */
#include "cli.h"

#include "migumi/geom2.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const help_geom =
    "usage: migumi geom OP [OPTIONS] IN.json [B.json] [-o OUT.json] [--svg FILE]\n"
    "\n"
    "Run the exact 2D arc kernel (lines and circular arcs, no polygonisation) on shapes\n"
    "stored as JSON:\n"
    "\n"
    "  {\"units\": \"mm\", \"loops\": [[[x, y, bulge], ...], ...]}\n"
    "\n"
    "Each loop is a closed list of vertices (do not repeat the first one at the end).\n"
    "The segment from a vertex to the next is straight for bulge 0, otherwise a circular\n"
    "arc with bulge = tan(sweep/4) (+ = counter-clockwise; 1 = half circle). The bulge\n"
    "may be left out ([x, y]). Loops may have either orientation; the region is read\n"
    "with the even-odd rule (a loop inside another is a hole). Output is normalised:\n"
    "outer loops counter-clockwise, holes clockwise, no crossings.\n"
    "\n"
    "operations:\n"
    "  info IN.json                     area, perimeter, loop count and bounding box\n"
    "  open --radius R IN.json          what a round bit of radius R can reach: every\n"
    "                                   inside corner is rounded, slivers narrower\n"
    "                                   than 2R vanish (erode, then dilate)\n"
    "  close --radius R IN.json         fill notches narrower than 2R (dilate, then erode)\n"
    "  erode --radius R IN.json         shrink by R\n"
    "  dilate --radius R IN.json        grow by R (outside corners become arcs)\n"
    "  offset --distance D IN.json      grow by D (D < 0 shrinks)\n"
    "  mill-path --radius R IN.json     the bit centre's path: boundary of erode(IN, R)\n"
    "  boolean --op OP A.json B.json    OP is union, intersection, difference (A - B) or xor\n"
    "\n"
    "options:\n"
    "  -r, --radius R     radius (>= 0) for open/close/erode/dilate/mill-path\n"
    "  -d, --distance D   signed distance for offset\n"
    "  --op OP            boolean operation\n"
    "  -o OUT.json        write the result there (atomically) instead of stdout\n"
    "  --svg FILE         also draw the input (grey) and the result (blue) as SVG\n"
    "  --json             (info) print the same JSON fields as the other operations\n"
    "\n"
    "Output JSON has \"units\", \"area\", \"perimeter\" and \"loops\"; it can be read back\n"
    "as input. Exit codes: 0 ok, 1 failure, 2 usage error, 3 bad input (malformed JSON,\n"
    "non-finite numbers, loops with fewer than 2 vertices, zero-length segments,\n"
    "negative or absurd radius).\n"
    "\n"
    "example: a 40 x 20 mm rectangle opened by a 1/4\" bit (r = 3.175 mm): its area\n"
    "drops by (4 - pi) r^2 = 8.65 mm^2 as the four corners become arcs.\n"
    "  echo '{\"units\":\"mm\",\"loops\":[[[0,0],[40,0],[40,20],[0,20]]]}' > rect.json\n"
    "  migumi geom open --radius 3.175 rect.json --svg rect.svg\n"
    "  migumi geom boolean --op difference rect.json hole.json -o out.json\n";

/* Largest radius/distance and coordinate magnitude accepted (input units). */
#define GEOM_MAX_LEN 1e9
#define GEOM_MAX_BULGE 1e6

typedef struct geom_input {
    const char *path;
    char units[32];
    mg_loop *raw;    /* loops as read */
    size_t nraw;
    mg_shape shape;  /* normalised */
} geom_input;

static void input_free(geom_input *in)
{
    for (size_t i = 0; i < in->nraw; i++)
        mg_loop_free(&in->raw[i]);
    free(in->raw);
    in->raw = NULL;
    in->nraw = 0;
    mg_shape_free(&in->shape);
}

static int bad_input(const char *path, const char *fmt, const char *detail)
{
    fprintf(stderr, "%s: error: ", path);
    fprintf(stderr, fmt, detail);
    fputc('\n', stderr);
    return EXIT_BADINPUT;
}

/* Read and validate one shape file. Returns an exit code (EXIT_OK_ on success). */
static int load_shape(const char *path, geom_input *in)
{
    memset(in, 0, sizeof *in);
    in->path = path;
    snprintf(in->units, sizeof in->units, "mm");
    mg_error err;
    mg_error_clear(&err);
    char *text = NULL;
    size_t len = 0;
    if (mg_read_file(path, &text, &len, &err) != MG_OK) {
        if (!err.file[0])
            snprintf(err.file, sizeof err.file, "%s", path);
        return cli_report(&err);
    }
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    free(text);
    if (!root) {
        fprintf(stderr, "%s:%d:%d: error: malformed JSON: %s\n", path, jerr.line, jerr.column, jerr.text);
        return EXIT_BADINPUT;
    }
    int rc = EXIT_OK_;
    char msg[256];
    if (!json_is_object(root)) {
        rc = bad_input(path, "%s", "expected a JSON object {\"units\": \"mm\", \"loops\": [...]}");
        goto done;
    }
    json_t *units = json_object_get(root, "units");
    if (units) {
        const char *u = json_string_value(units);
        if (!u || !u[0] || strlen(u) >= sizeof in->units) {
            rc = bad_input(path, "%s", "\"units\" must be a short string such as \"mm\"");
            goto done;
        }
        snprintf(in->units, sizeof in->units, "%s", u);
    }
    json_t *loops = json_object_get(root, "loops");
    if (!json_is_array(loops)) {
        rc = bad_input(path, "%s", "missing \"loops\" array ({\"loops\": [[[x, y, bulge], ...], ...]})");
        goto done;
    }
    size_t nl = json_array_size(loops);
    in->raw = nl ? calloc(nl, sizeof *in->raw) : NULL;
    if (nl && !in->raw) {
        fprintf(stderr, "%s: error: out of memory\n", path);
        rc = EXIT_FAIL;
        goto done;
    }
    for (size_t li = 0; li < nl; li++) {
        json_t *jl = json_array_get(loops, li);
        if (!json_is_array(jl)) {
            snprintf(msg, sizeof msg, "loop %zu is not an array of vertices", li);
            rc = bad_input(path, "%s", msg);
            goto done;
        }
        size_t nv = json_array_size(jl);
        if (nv < 2) {
            snprintf(msg, sizeof msg, "loop %zu has %zu vertices; a closed loop needs at least 2 (3 without arcs)", li,
                     nv);
            rc = bad_input(path, "%s", msg);
            goto done;
        }
        if (mg_loop_init(&in->raw[li], nv, &err) != MG_OK) {
            snprintf(err.file, sizeof err.file, "%s", path);
            rc = cli_report(&err);
            goto done;
        }
        in->nraw = li + 1;
        mg_loop *l = &in->raw[li];
        bool has_arc = false;
        for (size_t vi = 0; vi < nv; vi++) {
            json_t *jv = json_array_get(jl, vi);
            size_t nc = json_is_array(jv) ? json_array_size(jv) : 0;
            if (nc != 2 && nc != 3) {
                snprintf(msg, sizeof msg, "loop %zu vertex %zu must be [x, y] or [x, y, bulge]", li, vi);
                rc = bad_input(path, "%s", msg);
                goto done;
            }
            double c[3] = {0, 0, 0};
            for (size_t k = 0; k < nc; k++) {
                json_t *num = json_array_get(jv, k);
                if (!json_is_number(num)) {
                    snprintf(msg, sizeof msg, "loop %zu vertex %zu: element %zu is not a number", li, vi, k);
                    rc = bad_input(path, "%s", msg);
                    goto done;
                }
                c[k] = json_number_value(num);
                double lim = k < 2 ? GEOM_MAX_LEN : GEOM_MAX_BULGE;
                if (!isfinite(c[k]) || fabs(c[k]) > lim) {
                    snprintf(msg, sizeof msg, "loop %zu vertex %zu: %s %g is out of range (|value| <= %g)", li, vi,
                             k < 2 ? "coordinate" : "bulge", c[k], lim);
                    rc = bad_input(path, "%s", msg);
                    goto done;
                }
            }
            l->v[vi].x = c[0];
            l->v[vi].y = c[1];
            l->v[vi].bulge = c[2];
            has_arc |= c[2] != 0.0;
        }
        for (size_t vi = 0; vi < nv; vi++) {
            mg_vertex a = l->v[vi], b = l->v[(vi + 1) % nv];
            if (a.x == b.x && a.y == b.y) {
                if (vi + 1 == nv)
                    snprintf(msg, sizeof msg,
                             "loop %zu: the last vertex repeats the first (zero-length segment); loops are closed "
                             "implicitly, leave it out",
                             li);
                else
                    snprintf(msg, sizeof msg, "loop %zu: zero-length segment from vertex %zu to %zu", li, vi, vi + 1);
                rc = bad_input(path, "%s", msg);
                goto done;
            }
        }
        if (nv == 2 && !has_arc) {
            snprintf(msg, sizeof msg, "loop %zu has 2 vertices and no arc: it encloses nothing", li);
            rc = bad_input(path, "%s", msg);
            goto done;
        }
    }
    if (mg_shape_from_loops(in->raw, in->nraw, &in->shape, &err) != MG_OK) {
        if (!err.file[0])
            snprintf(err.file, sizeof err.file, "%s", path);
        rc = cli_report(&err);
    }
done:
    json_decref(root);
    if (rc != EXIT_OK_)
        input_free(in);
    return rc;
}

static double tidy(double v)
{
    return v == 0.0 ? 0.0 : v; /* no "-0" */
}

static void json_shape(mg_buf *b, const char *units, const mg_shape *s)
{
    mg_bbox2 bb = mg_shape_bbox(s);
    mg_buf_printf(b, "{\n  \"units\": \"%s\",\n  \"area\": %.17g,\n  \"perimeter\": %.17g,\n", units,
                  tidy(mg_shape_area(s)), tidy(mg_shape_perimeter(s)));
    mg_buf_printf(b, "  \"loop_count\": %zu,\n", s->n);
    if (s->n && bb.minx <= bb.maxx)
        mg_buf_printf(b, "  \"bbox\": [%.17g, %.17g, %.17g, %.17g],\n", tidy(bb.minx), tidy(bb.miny),
                      tidy(bb.maxx), tidy(bb.maxy));
    mg_buf_printf(b, "  \"loops\": [");
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        mg_buf_printf(b, "%s\n    [", li ? "," : "");
        for (size_t i = 0; i < l->n; i++)
            mg_buf_printf(b, "%s[%.17g, %.17g, %.17g]", i ? ", " : "", tidy(l->v[i].x), tidy(l->v[i].y),
                          tidy(l->v[i].bulge));
        mg_buf_printf(b, "]");
    }
    mg_buf_printf(b, "%s]\n}\n", s->n ? "\n  " : "");
}

static bool shape_finite(const mg_shape *s)
{
    for (size_t li = 0; li < s->n; li++)
        for (size_t i = 0; i < s->loops[li].n; i++) {
            const mg_vertex *v = &s->loops[li].v[i];
            if (!isfinite(v->x) || !isfinite(v->y) || !isfinite(v->bulge))
                return false;
        }
    return true;
}

static void bbox_grow(mg_bbox2 *bb, mg_bbox2 o)
{
    if (o.minx > o.maxx)
        return;
    bb->minx = fmin(bb->minx, o.minx);
    bb->miny = fmin(bb->miny, o.miny);
    bb->maxx = fmax(bb->maxx, o.maxx);
    bb->maxy = fmax(bb->maxy, o.maxy);
}

/* One SVG path of all loops of s (y flipped: SVG's y axis points down). */
static void svg_path(mg_buf *b, const mg_shape *s, const char *fill, const char *stroke, double opacity)
{
    if (!s || s->n == 0)
        return;
    mg_buf_printf(b, "  <path fill=\"%s\" fill-opacity=\"%.2f\" fill-rule=\"evenodd\" stroke=\"%s\" "
                     "stroke-width=\"1.5\" vector-effect=\"non-scaling-stroke\" d=\"",
                  fill, opacity, stroke);
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        if (l->n == 0)
            continue;
        mg_buf_printf(b, "%sM %.10g %.10g", li ? " " : "", l->v[0].x, tidy(-l->v[0].y));
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex a = l->v[i], c = l->v[(i + 1) % l->n];
            double chord = hypot(c.x - a.x, c.y - a.y);
            if (a.bulge == 0.0 || chord == 0.0) {
                mg_buf_printf(b, " L %.10g %.10g", c.x, tidy(-c.y));
                continue;
            }
            double r = chord * (1.0 + a.bulge * a.bulge) / (4.0 * fabs(a.bulge));
            int large = fabs(a.bulge) > 1.0;
            int sweep = a.bulge < 0.0; /* CCW in y-up is negative-angle in y-down */
            mg_buf_printf(b, " A %.10g %.10g 0 %d %d %.10g %.10g", r, r, large, sweep, c.x, tidy(-c.y));
        }
        mg_buf_printf(b, " Z");
    }
    mg_buf_printf(b, "\"/>\n");
}

static int write_svg(const char *path, const mg_shape *in1, const mg_shape *in2, const mg_shape *res)
{
    mg_bbox2 bb = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    if (in1)
        bbox_grow(&bb, mg_shape_bbox(in1));
    if (in2)
        bbox_grow(&bb, mg_shape_bbox(in2));
    if (res)
        bbox_grow(&bb, mg_shape_bbox(res));
    if (bb.minx > bb.maxx) {
        bb.minx = bb.miny = 0.0;
        bb.maxx = bb.maxy = 1.0;
    }
    double w = bb.maxx - bb.minx, h = bb.maxy - bb.miny;
    double margin = 0.05 * fmax(fmax(w, h), 1e-9);
    double vx = bb.minx - margin, vy = -bb.maxy - margin, vw = w + 2 * margin, vh = h + 2 * margin;
    double px = 800.0, py = 800.0 * vh / vw;
    if (py > 800.0) {
        py = 800.0;
        px = 800.0 * vw / vh;
    }
    mg_buf b = {0};
    mg_buf_printf(&b,
                  "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.0f\" height=\"%.0f\" "
                  "viewBox=\"%.10g %.10g %.10g %.10g\">\n",
                  fmax(px, 1.0), fmax(py, 1.0), vx, vy, vw, vh);
    mg_buf_printf(&b, "  <!-- migumi geom: input grey, result blue; y axis up as in the JSON -->\n");
    svg_path(&b, in1, "#9a9a9a", "#6b6b6b", 0.35);
    svg_path(&b, in2, "#c4c4c4", "#8a8a8a", 0.35);
    svg_path(&b, res, "#1f6feb", "#0b3d91", 0.40);
    mg_buf_printf(&b, "</svg>\n");
    mg_error err;
    mg_error_clear(&err);
    int rc = EXIT_OK_;
    if (b.failed) {
        fprintf(stderr, "%s: error: out of memory\n", path);
        rc = EXIT_FAIL;
    } else if (mg_write_file_atomic(path, b.data, b.len, &err) != MG_OK) {
        if (!err.file[0])
            snprintf(err.file, sizeof err.file, "%s", path);
        rc = cli_report(&err);
    }
    mg_buf_free(&b);
    return rc;
}

static int emit(const char *out_path, const mg_buf *b)
{
    if (b->failed) {
        fprintf(stderr, "migumi geom: error: out of memory\n");
        return EXIT_FAIL;
    }
    if (!out_path) {
        if (fwrite(b->data, 1, b->len, stdout) != b->len || fflush(stdout) != 0) {
            fprintf(stderr, "migumi geom: error: cannot write to stdout\n");
            return EXIT_FAIL;
        }
        return EXIT_OK_;
    }
    mg_error err;
    mg_error_clear(&err);
    if (mg_write_file_atomic(out_path, b->data, b->len, &err) != MG_OK) {
        if (!err.file[0])
            snprintf(err.file, sizeof err.file, "%s", out_path);
        return cli_report(&err);
    }
    return EXIT_OK_;
}

static void info_text(mg_buf *b, const geom_input *in)
{
    const mg_shape *s = &in->shape;
    size_t outer = 0, holes = 0, verts = 0, arcs = 0;
    for (size_t li = 0; li < s->n; li++) {
        if (mg_loop_signed_area(&s->loops[li]) > 0)
            outer++;
        else
            holes++;
        verts += s->loops[li].n;
        for (size_t i = 0; i < s->loops[li].n; i++)
            arcs += s->loops[li].v[i].bulge != 0.0;
    }
    mg_bbox2 bb = mg_shape_bbox(s);
    mg_buf_printf(b, "%s\n", in->path);
    mg_buf_printf(b, "  loops      %zu (%zu outer, %zu holes; %zu as read)\n", s->n, outer, holes, in->nraw);
    mg_buf_printf(b, "  vertices   %zu (%zu arcs, %zu lines)\n", verts, arcs, verts - arcs);
    mg_buf_printf(b, "  area       %.10g %s^2\n", tidy(mg_shape_area(s)), in->units);
    mg_buf_printf(b, "  perimeter  %.10g %s\n", tidy(mg_shape_perimeter(s)), in->units);
    if (s->n && bb.minx <= bb.maxx)
        mg_buf_printf(b, "  bbox       [%.10g, %.10g] - [%.10g, %.10g] %s (%.10g x %.10g)\n", tidy(bb.minx),
                      tidy(bb.miny), tidy(bb.maxx), tidy(bb.maxy), in->units, bb.maxx - bb.minx, bb.maxy - bb.miny);
    else
        mg_buf_printf(b, "  bbox       empty\n");
}

typedef enum geom_op { OP_INFO, OP_OPEN, OP_CLOSE, OP_ERODE, OP_DILATE, OP_OFFSET, OP_MILL, OP_BOOLEAN } geom_op;

static const struct {
    const char *name;
    geom_op op;
} geom_ops[] = {{"info", OP_INFO},     {"open", OP_OPEN},     {"close", OP_CLOSE},    {"erode", OP_ERODE},
                {"dilate", OP_DILATE}, {"offset", OP_OFFSET}, {"mill-path", OP_MILL}, {"boolean", OP_BOOLEAN}};

/* Parse a length option. Returns 0 ok, else an exit code (2: not a number, 3: bad value). */
static int parse_len(const char *cmd, const char *opt, const char *s, bool signed_ok, double *out)
{
    if (!cli_parse_double(s, out)) {
        char *end = NULL;
        double v = strtod(s, &end);
        if (s[0] && end && *end == '\0' && !isfinite(v)) {
            fprintf(stderr, "migumi %s: error: %s must be finite (got '%s')\n", cmd, opt, s);
            return EXIT_BADINPUT;
        }
        return cli_usage_error(cmd, "%s expects a number, got '%s'", opt, s);
    }
    if (!signed_ok && *out < 0) {
        fprintf(stderr, "migumi %s: error: %s must be >= 0 (got %g); use erode/offset to shrink\n", cmd, opt, *out);
        return EXIT_BADINPUT;
    }
    if (fabs(*out) > GEOM_MAX_LEN) {
        fprintf(stderr, "migumi %s: error: %s %g is absurd (|value| <= %g)\n", cmd, opt, *out, GEOM_MAX_LEN);
        return EXIT_BADINPUT;
    }
    return 0;
}

int cmd_geom(int argc, char **argv)
{
    const char *cmd = "geom";
    if (argc < 2)
        return cli_usage_error(cmd, "missing operation (info, open, close, erode, dilate, offset, mill-path, boolean)");
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        fputs(help_geom, stdout);
        return EXIT_OK_;
    }
    geom_op op = OP_INFO;
    bool found = false;
    for (size_t i = 0; i < sizeof geom_ops / sizeof geom_ops[0]; i++)
        if (!strcmp(argv[1], geom_ops[i].name)) {
            op = geom_ops[i].op;
            found = true;
        }
    if (!found)
        return cli_usage_error(cmd, "unknown operation '%s'", argv[1]);

    const char *files[2] = {NULL, NULL};
    size_t nfiles = 0;
    const char *out_path = NULL, *svg_path_arg = NULL, *opname = NULL, *radius_s = NULL, *dist_s = NULL;
    bool json_info = false;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        const char **slot = NULL;
        const char *val = NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(help_geom, stdout);
            return EXIT_OK_;
        }
        if (!strcmp(a, "--json")) {
            json_info = true;
            continue;
        }
        static const struct {
            const char *lng, *shrt;
            int which;
        } opts[] = {{"--radius", "-r", 0}, {"--distance", "-d", 1}, {"--op", NULL, 2}, {"--output", "-o", 3},
                    {"--svg", NULL, 4}};
        for (size_t k = 0; k < sizeof opts / sizeof opts[0] && !slot; k++) {
            size_t ll = strlen(opts[k].lng);
            const char **dst[] = {&radius_s, &dist_s, &opname, &out_path, &svg_path_arg};
            if (!strcmp(a, opts[k].lng) || (opts[k].shrt && !strcmp(a, opts[k].shrt))) {
                if (i + 1 >= argc)
                    return cli_usage_error(cmd, "%s needs a value", a);
                slot = dst[opts[k].which];
                val = argv[++i];
            } else if (!strncmp(a, opts[k].lng, ll) && a[ll] == '=') {
                slot = dst[opts[k].which];
                val = a + ll + 1;
            }
        }
        if (slot) {
            *slot = val;
            continue;
        }
        if (a[0] == '-' && a[1] != '\0')
            return cli_usage_error(cmd, "unknown option '%s'", a);
        if (nfiles >= 2)
            return cli_usage_error(cmd, "too many input files");
        files[nfiles++] = a;
    }
    const char *opstr = argv[1];
    size_t need = op == OP_BOOLEAN ? 2 : 1;
    if (nfiles != need)
        return cli_usage_error(cmd, "%s takes %zu input file%s, got %zu", opstr, need, need == 1 ? "" : "s", nfiles);
    bool uses_radius = op == OP_OPEN || op == OP_CLOSE || op == OP_ERODE || op == OP_DILATE || op == OP_MILL;
    if (uses_radius && !radius_s)
        return cli_usage_error(cmd, "%s needs --radius R", opstr);
    if (!uses_radius && radius_s)
        return cli_usage_error(cmd, "--radius is not used by %s", opstr);
    if (op == OP_OFFSET && !dist_s)
        return cli_usage_error(cmd, "offset needs --distance D");
    if (op != OP_OFFSET && dist_s)
        return cli_usage_error(cmd, "--distance is only used by offset");
    if (op == OP_BOOLEAN && !opname)
        return cli_usage_error(cmd, "boolean needs --op union|intersection|difference|xor");
    if (op != OP_BOOLEAN && opname)
        return cli_usage_error(cmd, "--op is only used by boolean");
    if (op != OP_INFO && json_info)
        return cli_usage_error(cmd, "--json is only used by info (other operations always print JSON)");
    mg_boolop bop = MG_BOOL_UNION;
    if (opname) {
        static const char *names[] = {"union", "intersection", "difference", "xor"};
        static const mg_boolop ops[] = {MG_BOOL_UNION, MG_BOOL_INTERSECTION, MG_BOOL_DIFFERENCE, MG_BOOL_XOR};
        bool ok = false;
        for (size_t k = 0; k < 4; k++)
            if (!strcmp(opname, names[k])) {
                bop = ops[k];
                ok = true;
            }
        if (!ok)
            return cli_usage_error(cmd, "--op must be union, intersection, difference or xor, got '%s'", opname);
    }
    double amount = 0.0;
    char sub[64];
    snprintf(sub, sizeof sub, "geom %s", opstr);
    if (radius_s) {
        int rc = parse_len(sub, "--radius", radius_s, false, &amount);
        if (rc)
            return rc;
    }
    if (dist_s) {
        int rc = parse_len(sub, "--distance", dist_s, true, &amount);
        if (rc)
            return rc;
    }

    for (size_t k = 0; k < nfiles; k++)
        if (cli_check_output(cmd, files[k], out_path) != EXIT_OK_ ||
            cli_check_output(cmd, files[k], svg_path_arg) != EXIT_OK_)
            return EXIT_USAGE;
    geom_input in[2];
    memset(in, 0, sizeof in);
    int rc = load_shape(files[0], &in[0]);
    if (rc != EXIT_OK_)
        return rc;
    if (need == 2) {
        rc = load_shape(files[1], &in[1]);
        if (rc != EXIT_OK_) {
            input_free(&in[0]);
            return rc;
        }
        if (strcmp(in[0].units, in[1].units) != 0) {
            fprintf(stderr, "%s: error: units \"%s\" differ from \"%s\" in %s\n", files[1], in[1].units, in[0].units,
                    files[0]);
            input_free(&in[0]);
            input_free(&in[1]);
            return EXIT_BADINPUT;
        }
    }

    mg_buf b = {0};
    mg_shape res = {NULL, 0};
    bool have_res = false;
    if (op == OP_INFO) {
        if (json_info)
            json_shape(&b, in[0].units, &in[0].shape);
        else
            info_text(&b, &in[0]);
    } else {
        mg_error err;
        mg_error_clear(&err);
        mg_status st = MG_OK;
        const mg_shape *s = &in[0].shape;
        switch (op) {
        case OP_OPEN:
            st = mg_shape_open(s, amount, &res, &err);
            break;
        case OP_CLOSE:
            st = mg_shape_close(s, amount, &res, &err);
            break;
        case OP_ERODE:
            st = mg_shape_erode(s, amount, &res, &err);
            break;
        case OP_DILATE:
            st = mg_shape_dilate(s, amount, &res, &err);
            break;
        case OP_OFFSET:
            st = mg_shape_offset(s, amount, &res, &err);
            break;
        case OP_MILL:
            st = mg_shape_mill_path(s, amount, &res, &err);
            break;
        case OP_BOOLEAN:
            st = mg_shape_boolean(s, &in[1].shape, bop, &res, &err);
            break;
        case OP_INFO:
            break;
        }
        if (st != MG_OK) {
            if (!err.file[0])
                snprintf(err.file, sizeof err.file, "%s", files[0]);
            rc = cli_report(&err);
            goto out;
        }
        have_res = true;
        if (!shape_finite(&res)) {
            fprintf(stderr, "%s: error: internal error: the %s result has non-finite coordinates\n", files[0], opstr);
            rc = EXIT_FAIL;
            goto out;
        }
        json_shape(&b, in[0].units, &res);
    }
    if (svg_path_arg) {
        rc = write_svg(svg_path_arg, &in[0].shape, need == 2 ? &in[1].shape : NULL, have_res ? &res : NULL);
        if (rc != EXIT_OK_)
            goto out;
    }
    rc = emit(out_path, &b);
out:
    mg_buf_free(&b);
    mg_shape_free(&res);
    input_free(&in[0]);
    input_free(&in[1]);
    return rc;
}
