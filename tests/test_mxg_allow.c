/* `allow end_grain` (docs/mxg-language.md, section 6; issue #14): the user allows
 * setups on a part's end grain, in the part or for every part at the top level.
 *  - the parser sets the flag on the named parts, or on every part (declared before or
 *    after the statement);
 *  - the writer writes it back (once at the top when every part has it, else in each
 *    part) and the model reads back equal; mg_joint_equal tells the flag apart;
 *  - the MiGumi JSON interop keeps it in x-migumi.allow_end_grain (part names) and reads
 *    it back equal;
 *  - joints/finger-joint.mxg allows it on every part (boards and pin). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "migumi/mxg.h"
#include "testutil.h"

static const char *const PARTS = "part a { stock box(min = [0, 0, 0], max = [10, 90, 15]) }\n"
                                 "part b { stock box(min = [0, 0, 15], max = [10, 90, 30])%s }\n"
                                 "part c { stock box(min = [0, 0, 30], max = [10, 90, 45]) }\n";

static mg_joint *parse(const char *text)
{
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_mxg_parse(text, strlen(text), "<allow>", NULL, 0, &j, &err), &err);
    return j;
}

/* the parts' three files: the statement on top, after the parts, in part b only */
static mg_joint *variant(int v)
{
    char parts[512], text[1024];
    snprintf(parts, sizeof parts, PARTS, v == 2 ? "; allow end_grain" : "");
    snprintf(text, sizeof text, "%s%s%s", v == 0 ? "allow end_grain\n" : "", parts, v == 1 ? "allow end_grain\n" : "");
    return parse(text);
}

static char *write_mxg(const mg_joint *j)
{
    mg_buf b = {0};
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_mxg_write(j, &b, &err), &err);
    char *s = malloc(b.len + 1);
    assert_non_null(s);
    memcpy(s, b.data, b.len);
    s[b.len] = '\0';
    mg_buf_free(&b);
    return s;
}

static size_t count(const char *s, const char *what)
{
    size_t n = 0;
    for (const char *p = strstr(s, what); p; p = strstr(p + 1, what))
        n++;
    return n;
}

static void assert_equal_joints(const mg_joint *a, const mg_joint *b, const char *what)
{
    char why[256] = "";
    if (!mg_joint_equal(a, b, 1e-9, why, sizeof why))
        fail_msg("%s: the joints differ: %s", what, why);
}

static void test_parse(void **state)
{
    (void)state;
    for (int v = 0; v < 3; v++) {
        mg_joint *j = variant(v);
        assert_int_equal(j->nparts, 3);
        for (size_t i = 0; i < 3; i++)
            assert_int_equal(j->parts[i].allow_end_grain, v < 2 || i == 1);
        mg_joint_free(j);
    }
    mg_joint *all = variant(0), *one = variant(2);
    char why[256] = "";
    assert_false(mg_joint_equal(all, one, 1e-9, why, sizeof why));
    assert_non_null(strstr(why, "end grain"));
    mg_joint_free(all);
    mg_joint_free(one);
}

static void test_mxg_round_trip(void **state)
{
    (void)state;
    for (int v = 0; v < 3; v++) {
        mg_joint *j = variant(v);
        char *text = write_mxg(j);
        /* every part: one top-level statement; part b alone: one in the part */
        assert_int_equal(count(text, "allow end_grain"), 1);
        assert_int_equal(count(text, "\nallow end_grain\n"), v < 2);
        mg_joint *back = parse(text);
        assert_equal_joints(j, back, "via .mxg");
        mg_joint_free(back);
        free(text);
        mg_joint_free(j);
    }
}

static void test_json_round_trip(void **state)
{
    (void)state;
    for (int v = 0; v < 3; v++) {
        mg_joint *j = variant(v);
        mg_buf b = {0};
        mg_error err;
        mg_error_clear(&err);
        assert_ok(mg_json_export(j, NULL, &b, &err), &err);
        char *text = malloc(b.len + 1);
        assert_non_null(text);
        memcpy(text, b.data, b.len);
        text[b.len] = '\0';
        const char *want = v < 2 ? "\"allow_end_grain\": [\"a\", \"b\", \"c\"]" : "\"allow_end_grain\": [\"b\"]";
        if (!strstr(text, want))
            fail_msg("the export has no %s", want);
        mg_joint *back = NULL;
        assert_ok(mg_json_import(b.data, b.len, "<allow.json>", NULL, &back, NULL, &err), &err);
        assert_equal_joints(j, back, "via JSON");
        mg_joint_free(back);
        free(text);
        mg_buf_free(&b);
        mg_joint_free(j);
    }
}

static void test_finger_joint(void **state)
{
    (void)state;
    char path[1024];
    mg_test_path(path, sizeof path, MG_SOURCE_DIR, "joints/finger-joint.mxg");
    mg_joint *j = NULL;
    mg_error err;
    mg_error_clear(&err);
    assert_ok(mg_mxg_load(path, NULL, 0, &j, &err), &err);
    for (size_t i = 0; i < j->nparts; i++)
        assert_true(j->parts[i].allow_end_grain);
    mg_joint_free(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse),
        cmocka_unit_test(test_mxg_round_trip),
        cmocka_unit_test(test_json_round_trip),
        cmocka_unit_test(test_finger_joint),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
