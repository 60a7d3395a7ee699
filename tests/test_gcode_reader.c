/* G-code reader: modal state, units, distance modes, arcs in every plane and form, the
 * arc check, comments and line numbers, warnings, lenient mode, the setup comment. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "testutil.h"

#include "migumi/gcode.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static mg_gcode *parse_ok(const char *text, bool lenient, mg_warnings *w)
{
    mg_gcode *g = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_gcode_opts o = mg_gcode_opts_default();
    o.lenient = lenient;
    if (mg_gcode_parse(text, strlen(text), "t.nc", &o, &g, w, &err) != MG_OK) {
        char line[2048];
        mg_error_format(&err, line, sizeof line);
        fail_msg("unexpected error: %s", line);
    }
    return g;
}

static void parse_bad(const char *text, int line, int col, const char *want)
{
    mg_gcode *g = NULL;
    mg_error err;
    mg_error_clear(&err);
    mg_status st = mg_gcode_parse(text, strlen(text), "t.nc", NULL, &g, NULL, &err);
    if (st != MG_ERR_INPUT)
        fail_msg("expected an error containing '%s' for: %s", want, text);
    assert_null(g);
    if (!strstr(err.msg, want) || err.line != line || (col && err.col != col))
        fail_msg("got %d:%d '%s', expected %d:%d '%s'", err.line, err.col, err.msg, line, col, want);
}

static void assert_vec(mg_vec3 a, double x, double y, double z)
{
    assert_near(a.x, x, 1e-9);
    assert_near(a.y, y, 1e-9);
    assert_near(a.z, z, 1e-9);
}

#define START "G21 G90 G0 X0 Y0 Z0\n"

static void test_lines_modal(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok(START "G1 X10 F500\nY5\nN30 Z-1 ; comment\n(only a comment)\nG0 X0\n", false, NULL);
    assert_int_equal(g->nmoves, 4);
    assert_vec(g->moves[0].b, 10, 0, 0);
    assert_false(g->moves[0].rapid);
    assert_near(g->moves[0].feed, 500, 0);
    assert_vec(g->moves[1].b, 10, 5, 0); /* modal G1 and F */
    assert_int_equal(g->moves[1].line, 3);
    assert_vec(g->moves[2].b, 10, 5, -1);
    assert_int_equal(g->moves[2].line, 4);
    assert_true(g->moves[3].rapid);
    assert_int_equal(g->moves[3].line, 6);
    mg_gcode_free(g);
}

static void test_relative_and_inches(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok(START "G91 G1 X1 Y2 F100\nX1\nG90 G20 X1 F10\n", false, NULL);
    assert_int_equal(g->nmoves, 3);
    assert_vec(g->moves[0].b, 1, 2, 0);
    assert_vec(g->moves[1].b, 2, 2, 0);
    assert_vec(g->moves[2].b, 25.4, 2, 0);
    assert_near(g->moves[2].feed, 254, 1e-9); /* F in inches per minute */
    assert_near(g->moves[0].feed, 100, 0);
    assert_true(g->inch);
    mg_gcode_free(g);
}

static void test_arc_ij_quarter(void **st)
{
    (void)st;
    /* Counter-clockwise quarter from (10, 0) to (0, 10) around the origin. */
    mg_gcode *g = parse_ok("G0 X10 Y0 Z0\nG3 X0 Y10 I-10 J0 F100\nG2 X10 Y0 I0 J-10\n", false, NULL);
    assert_int_equal(g->nmoves, 2);
    const mg_gc_move *m = &g->moves[0];
    assert_true(m->arc);
    assert_vec(m->c, 0, 0, 0);
    assert_near(m->radius, 10, 1e-12);
    assert_near(m->sweep, MG_PI / 2, 1e-12);
    assert_vec(mg_gc_move_point(m, 0.5), 10 * cos(MG_PI / 4), 10 * sin(MG_PI / 4), 0);
    assert_near(mg_gc_move_length(m), 5 * MG_PI, 1e-9);
    assert_near(g->moves[1].sweep, -MG_PI / 2, 1e-12);
    mg_gcode_free(g);
}

static void test_arc_full_circle_and_helix(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok("G0 X5 Y0 Z0\nG2 I-5 J0 F100\nG3 X5 Y0 Z-2 I-5\n", false, NULL);
    assert_int_equal(g->nmoves, 2);
    assert_near(g->moves[0].sweep, -2 * MG_PI, 1e-12);
    assert_near(g->moves[1].sweep, 2 * MG_PI, 1e-12);
    assert_vec(mg_gc_move_point(&g->moves[1], 0.5), -5, 0, -1); /* halfway round and down */
    assert_near(mg_gc_move_length(&g->moves[1]), hypot(10 * MG_PI, 2), 1e-9);
    mg_gcode_free(g);
}

static void test_arc_r_forms(void **st)
{
    (void)st;
    /* R > 0: the short way; R < 0: the long way, centre mirrored across the chord. */
    mg_gcode *g = parse_ok("G0 X10 Y0 Z0\nG3 X0 Y10 R10 F100\nG0 X10 Y0\nG3 X0 Y10 R-10\nG0 X10 Y0\n"
                           "G2 X0 Y10 R10\n", false, NULL);
    assert_int_equal(g->nmoves, 5);
    assert_vec(g->moves[0].c, 0, 0, 0);
    assert_near(g->moves[0].sweep, MG_PI / 2, 1e-9);
    assert_vec(g->moves[2].c, 10, 10, 0);
    assert_near(g->moves[2].sweep, 3 * MG_PI / 2, 1e-9);
    assert_vec(g->moves[4].c, 10, 10, 0); /* clockwise short way */
    assert_near(g->moves[4].sweep, -MG_PI / 2, 1e-9);
    mg_gcode_free(g);
}

static void test_arc_planes(void **st)
{
    (void)st;
    /* G18: (Z, X) counter-clockwise seen from +Y; from X10 to X-10 over the top. */
    mg_gcode *g = parse_ok("G0 X10 Y0 Z0\nG18 G2 X-10 Z0 I-10 K0 F100\nG19 G0 X0 Y10 Z0\nG3 Y0 Z10 J-10 K0\n",
                           false, NULL);
    assert_int_equal(g->nmoves, 3);
    const mg_gc_move *a = &g->moves[0];
    assert_int_equal(a->plane, MG_GC_ZX);
    assert_vec(mg_gc_move_point(a, 0.5), 0, 0, 10); /* G2 in ZX goes over +Z */
    const mg_gc_move *b = &g->moves[2];
    assert_int_equal(b->plane, MG_GC_YZ);
    assert_vec(mg_gc_move_point(b, 0.5), 0, 10 * cos(MG_PI / 4), 10 * sin(MG_PI / 4));
    mg_gcode_free(g);
}

static void test_arc_absolute_centre(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok("G0 X10 Y0 Z0\nG90.1 G3 X0 Y10 I0 J0 F100\n", false, NULL);
    assert_vec(g->moves[0].c, 0, 0, 0);
    mg_gcode_free(g);
}

/* GRBL's check: more than 0.005 mm AND more than 0.5 mm or 0.1% of r. */
static void test_arc_check(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok("G0 X100 Y0 Z0\nG3 X0 Y100.09 I-100 J0 F100\n", false, NULL); /* 0.09 <= 0.1 */
    assert_true(g->moves[0].arc);
    assert_int_equal(g->nmoves, 2); /* the controller's closing segment to the end */
    assert_vec(g->moves[1].b, 0, 100.09, 0);
    mg_gcode_free(g);
    g = parse_ok("G0 X1 Y0 Z0\nG3 X0 Y1.004 I-1 J0 F100\n", false, NULL); /* 0.004 <= 0.005 */
    mg_gcode_free(g);
    parse_bad("G0 X100 Y0 Z0\nG3 X0 Y100.2 I-100 J0 F100\n", 2, 1, "off its radius");
    parse_bad("G0 X1 Y0 Z0\nG3 X0 Y1.006 I-1 J0 F100\n", 2, 1, "off its radius");
}

static void test_unknown_position(void **st)
{
    (void)st;
    /* Rapids may set the position axis by axis; the first one establishes it unsimulated. */
    mg_gcode *g = parse_ok("G0 Z10\nG0 X1 Y1\nG0 Z1\nG1 Z-1 F100\n", false, NULL);
    assert_int_equal(g->nmoves, 2);
    assert_vec(g->moves[0].a, 1, 1, 10);
    mg_gcode_free(g);
    parse_bad("G0 Z10\nG1 X1 F100\n", 2, 1, "unknown position");
}

static void test_warnings_and_end(void **st)
{
    (void)st;
    mg_warnings w = {0};
    mg_gcode *g = parse_ok("%\nG54 G64\n" START "M30\nG1 X5 F100\n%\n", false, &w);
    assert_int_equal(g->nmoves, 0);
    assert_int_equal(w.count, 3);
    assert_non_null(strstr(w.items[0], "t.nc:2:1: warning: G54"));
    assert_non_null(strstr(w.items[1], "t.nc:2:5: warning: G64"));
    assert_non_null(strstr(w.items[2], "t.nc:5:1: warning: text after the program end"));
    mg_warnings_free(&w);
    mg_gcode_free(g);
}

static void test_lenient(void **st)
{
    (void)st;
    const char *text = START "G1 X5 Q3 F100\nM8\nG43 H1\nG1 Y5\n";
    parse_bad(text, 2, 7, "word 'Q' is not supported");
    mg_warnings w = {0};
    mg_gcode *g = parse_ok(text, true, &w);
    assert_int_equal(g->nmoves, 2);
    assert_int_equal(w.count, 3); /* Q, H and G43; M8 (coolant) is accepted */
    assert_non_null(strstr(w.items[0], "t.nc:2:7: warning: word 'Q'"));
    assert_non_null(strstr(w.items[1], "t.nc:4:5: warning: word 'H'"));
    assert_non_null(strstr(w.items[2], "t.nc:4:1: warning: G43"));
    mg_warnings_free(&w);
    mg_gcode_free(g);
}

static void test_spindle_tool_dwell(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok(START "T2 M6\nS12000 M3\nG4 P1.5\nG1 X1 F100\nM5\nG1 X2\n", false, NULL);
    assert_int_equal(g->nmoves, 2);
    assert_int_equal(g->moves[0].tool, 2);
    assert_near(g->moves[0].spindle, 12000, 0);
    assert_near(g->moves[1].spindle, 0, 0);
    assert_near(g->dwell_s, 1.5, 0);
    mg_gcode_free(g);
}

static void test_case_and_spaces(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok("g0x0y0z0\ng1 x 1.5 y-.5 f+100\n", false, NULL);
    assert_vec(g->moves[0].b, 1.5, -0.5, 0);
    mg_gcode_free(g);
}

static void test_setup_comment(void **st)
{
    (void)st;
    mg_gcode *g = parse_ok("( migumi-setup part=left setup=2 origin=15,0,0 u=0,1,0 v=0,0,1 n=1,0,0 r=3.175 "
                           "flute=22 plunge=250)\nG0 X0 Y0 Z0\n", false, NULL);
    assert_true(g->have_setup);
    const mg_gc_setup *s = &g->setup;
    assert_string_equal(s->part, "left");
    assert_string_equal(s->name, "2");
    assert_near(s->tool_radius, 3.175, 0);
    assert_near(s->flute, 22, 0);
    assert_near(s->plunge_feed, 250, 0);
    mg_vec3 p = mg_gc_setup_to_part(s, mg_v3(1, 2, 3));
    assert_vec(p, 18, 1, 2);
    mg_vec3 q = mg_gc_setup_to_machine(s, p);
    assert_vec(q, 1, 2, 3);
    mg_gcode_free(g);
    /* n may be left out: it is u x v. */
    mg_gc_setup t;
    mg_error err;
    assert_int_equal(mg_gc_setup_parse("origin=0,0,0 u=0,1,0 v=0,0,1", "x", 1, 1, &t, &err), MG_OK);
    assert_vec(t.n, 1, 0, 0);
    assert_int_equal(mg_gc_setup_parse("origin=0,0,0 u=0,1,0", "x", 1, 1, &t, &err), MG_ERR_INPUT);
    /* migumi cam's line: 6 decimals, radius= */
    assert_int_equal(mg_gc_setup_parse("part=block setup=1 origin=0.000000,0.000000,30.000000 u=1.000000,0.000000,"
                                       "0.000000 v=0.000000,1.000000,0.000000 n=0.000000,0.000000,1.000000 "
                                       "radius=3.175000", "x", 1, 1, &t, &err), MG_OK);
    assert_near(t.tool_radius, 3.175, 0);
    assert_vec(t.origin, 0, 0, 30);
    assert_int_equal(mg_gc_setup_parse("origin=0,0,0 u=1,0,0 v=0,1,0 r=1 radius=2", "x", 1, 1, &t, &err), MG_ERR_INPUT);
    assert_int_equal(mg_gc_setup_parse("origin=0,0,0 u=0,1,0 v=0,0,1 r=-1", "x", 1, 1, &t, &err), MG_ERR_INPUT);
}

static void test_errors_located(void **st)
{
    (void)st;
    parse_bad(START "G1 X1 F100 Y2 X3\n", 2, 15, "given twice");
    parse_bad(START "G2 X1 Y1 I1 R1 F100\n", 2, 13, "either R or I/J/K");
    parse_bad(START "G17 G18\n", 2, 5, "conflicts");
    parse_bad(START "G1 X1 F100 (unclosed\n", 2, 12, "not closed");
    parse_bad("G0 X0 Y0 Z0\nG1 X1\n", 2, 1, "no feed rate");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lines_modal),         cmocka_unit_test(test_relative_and_inches),
        cmocka_unit_test(test_arc_ij_quarter),      cmocka_unit_test(test_arc_full_circle_and_helix),
        cmocka_unit_test(test_arc_r_forms),         cmocka_unit_test(test_arc_planes),
        cmocka_unit_test(test_arc_absolute_centre), cmocka_unit_test(test_arc_check),
        cmocka_unit_test(test_unknown_position),    cmocka_unit_test(test_warnings_and_end),
        cmocka_unit_test(test_lenient),             cmocka_unit_test(test_spindle_tool_dwell),
        cmocka_unit_test(test_case_and_spaces),     cmocka_unit_test(test_setup_comment),
        cmocka_unit_test(test_errors_located),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
