/* cam tools: the flat-end mill, its presets, key=value and JSON tool files.
 *
 * Preset numbers (docs/cam.md, "Tool presets"): catalogue sizes of two-flute up-cut
 * spiral bits, and feeds from the chip-load rule feed = rpm x flutes x chip load with
 * chip loads at the low end of published hardwood charts, for a hobby router. */
#include "migumi/cam.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const mg_cam_tool preset_quarter = {
    .name = "upcut-1/4",
    .diameter = 6.35, .flute_length = 31.75, .shank_diameter = 6.35, .stickout = 38.0,
    .flutes = 2, .rpm = 18000, .feed = 1500, .plunge_feed = 500,
    .stepdown = 3.0, .stepover = 0.4, .finish_allowance = 0.0,
};

static const mg_cam_tool preset_eighth = {
    .name = "upcut-1/8",
    .diameter = 3.175, .flute_length = 12.7, .shank_diameter = 3.175, .stickout = 19.0,
    .flutes = 2, .rpm = 20000, .feed = 800, .plunge_feed = 300,
    .stepdown = 1.5, .stepover = 0.4, .finish_allowance = 0.0,
};

/* A long-reach 1/4" bit (2" cutting length) for through-cuts of thick or diagonal
 * sections: slower and shallower against deflection. */
static const mg_cam_tool preset_quarter_long = {
    .name = "upcut-1/4-long",
    .diameter = 6.35, .flute_length = 50.8, .shank_diameter = 6.35, .stickout = 57.0,
    .flutes = 2, .rpm = 18000, .feed = 1000, .plunge_feed = 400,
    .stepdown = 2.0, .stepover = 0.4, .finish_allowance = 0.0,
};

mg_cam_tool mg_cam_tool_default(void) { return preset_quarter; }

mg_status mg_cam_tool_preset(const char *name, mg_cam_tool *out, mg_error *err)
{
    if (strcmp(name, "upcut-1/4") == 0 || strcmp(name, "1/4") == 0)
        *out = preset_quarter;
    else if (strcmp(name, "upcut-1/8") == 0 || strcmp(name, "1/8") == 0)
        *out = preset_eighth;
    else if (strcmp(name, "upcut-1/4-long") == 0)
        *out = preset_quarter_long;
    else
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown tool preset '%s' (upcut-1/4, upcut-1/4-long, upcut-1/8)", name);
    return MG_OK;
}

typedef struct field { const char *key; size_t off; } field;
#define F(k) {#k, offsetof(mg_cam_tool, k)}
static const field fields[] = {
    F(diameter), F(flute_length), F(shank_diameter), F(stickout), F(rpm), F(feed),
    F(plunge_feed), F(stepdown), F(stepover), F(finish_allowance),
};
#undef F
#define NFIELDS (sizeof fields / sizeof fields[0])

/* Set one key; value already parsed. */
static mg_status set_key(mg_cam_tool *t, const char *key, double v, const char *file, mg_error *err)
{
    if (strcmp(key, "radius") == 0) {
        t->diameter = 2 * v;
        return MG_OK;
    }
    if (strcmp(key, "flutes") == 0) {
        if (!(v >= 1 && v <= 16 && v == floor(v)))
            return mg_fail(err, MG_ERR_INPUT, file, 0, 0, "tool flutes must be an integer 1..16");
        t->flutes = (int)v;
        return MG_OK;
    }
    for (size_t i = 0; i < NFIELDS; i++)
        if (strcmp(key, fields[i].key) == 0) {
            *(double *)(void *)((char *)t + fields[i].off) = v;
            return MG_OK;
        }
    return mg_fail(err, MG_ERR_INPUT, file, 0, 0, "unknown tool key '%s'", key);
}

static mg_status set_name(mg_cam_tool *t, const char *key, const char *val, const char *file, mg_error *err)
{
    if (strcmp(key, "preset") == 0)
        return mg_cam_tool_preset(val, t, err);
    if (strcmp(key, "name") == 0) {
        if (strlen(val) >= sizeof t->name || strpbrk(val, "()\n\r"))
            return mg_fail(err, MG_ERR_INPUT, file, 0, 0, "tool name too long or has parentheses");
        snprintf(t->name, sizeof t->name, "%s", val);
        return MG_OK;
    }
    return mg_fail(err, MG_ERR_INPUT, file, 0, 0, "tool key '%s' needs a number", key);
}

static bool parse_num(const char *s, double *out)
{
    char *end;
    if (!*s)
        return false;
    *out = strtod(s, &end);
    return *end == '\0' && isfinite(*out);
}

mg_status mg_cam_tool_set(mg_cam_tool *t, const char *kv, mg_error *err)
{
    char *copy = mg_strdup(kv);
    if (!copy)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    mg_status st = MG_OK;
    char *save = NULL;
    for (char *item = strtok_r(copy, ",", &save); item && st == MG_OK; item = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(item, '=');
        if (!eq) {
            st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "tool setting '%s' is not key=value", item);
            break;
        }
        *eq = '\0';
        double v;
        if (strcmp(item, "preset") == 0 || strcmp(item, "name") == 0)
            st = set_name(t, item, eq + 1, NULL, err);
        else if (!parse_num(eq + 1, &v))
            st = mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "tool %s: '%s' is not a number", item, eq + 1);
        else
            st = set_key(t, item, v, NULL, err);
    }
    free(copy);
    return st;
}

mg_status mg_cam_tool_parse_json(mg_cam_tool *t, const char *text, size_t len, const char *file, mg_error *err)
{
    json_error_t je;
    json_t *root = json_loadb(text, len, 0, &je);
    if (!root)
        return mg_fail(err, MG_ERR_INPUT, file, je.line, je.column, "%s", je.text);
    mg_status st = MG_OK;
    if (!json_is_object(root))
        st = mg_fail(err, MG_ERR_INPUT, file, 1, 1, "a tool file is one JSON object");
    /* The preset first, so that the other keys modify it whatever their order. */
    json_t *pre = json_is_object(root) ? json_object_get(root, "preset") : NULL;
    if (st == MG_OK && pre)
        st = json_is_string(pre) ? mg_cam_tool_preset(json_string_value(pre), t, err)
                                 : mg_fail(err, MG_ERR_INPUT, file, 0, 0, "tool preset must be a string");
    const char *key;
    json_t *val;
    if (st == MG_OK)
        json_object_foreach(root, key, val) {
            if (strcmp(key, "preset") == 0)
                continue;
            if (json_is_string(val))
                st = set_name(t, key, json_string_value(val), file, err);
            else if (json_is_number(val))
                st = set_key(t, key, json_number_value(val), file, err);
            else
                st = mg_fail(err, MG_ERR_INPUT, file, 0, 0, "tool key '%s' needs a number", key);
            if (st != MG_OK)
                break;
        }
    json_decref(root);
    return st == MG_OK ? mg_cam_tool_check(t, err) : st;
}

mg_status mg_cam_tool_load(mg_cam_tool *t, const char *path, mg_error *err)
{
    char *text;
    size_t len;
    mg_status st = mg_read_file(path, &text, &len, err);
    if (st != MG_OK)
        return st;
    st = mg_cam_tool_parse_json(t, text, len, path, err);
    free(text);
    return st;
}

static mg_status range(double v, double lo, double hi, const char *what, mg_error *err)
{
    if (!(isfinite(v) && v >= lo && v <= hi))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "tool %s = %g is out of range [%g, %g]", what, v, lo, hi);
    return MG_OK;
}

mg_status mg_cam_tool_check(const mg_cam_tool *t, mg_error *err)
{
    mg_status st = MG_OK;
    if (st == MG_OK) st = range(t->diameter, 0.1, 100, "diameter", err);
    if (st == MG_OK) st = range(t->flute_length, 0.1, 500, "flute_length", err);
    if (st == MG_OK) st = range(t->shank_diameter, 0.1, 100, "shank_diameter", err);
    if (st == MG_OK) st = range(t->stickout, t->flute_length, 1000, "stickout (>= flute_length)", err);
    if (st == MG_OK) st = range(t->rpm, 1, 200000, "rpm", err);
    if (st == MG_OK) st = range(t->feed, 1, 100000, "feed", err);
    if (st == MG_OK) st = range(t->plunge_feed, 1, 100000, "plunge_feed", err);
    if (st == MG_OK) st = range(t->stepdown, 0.01, t->flute_length, "stepdown (<= flute_length)", err);
    if (st == MG_OK) st = range(t->stepover, 0.01, 1, "stepover", err);
    if (st == MG_OK) st = range(t->finish_allowance, 0, t->diameter, "finish_allowance", err);
    return st;
}

bool mg_cam_post_parse(const char *s, mg_cam_post *out)
{
    static const char *names[] = {"grbl", "linuxcnc", "opensbp"};
    for (int i = 0; i < 3; i++)
        if (strcmp(s, names[i]) == 0) {
            *out = (mg_cam_post)i;
            return true;
        }
    return false;
}

const char *mg_cam_post_name(mg_cam_post p)
{
    return p == MG_POST_LINUXCNC ? "linuxcnc" : p == MG_POST_OPENSBP ? "opensbp" : "grbl";
}

const char *mg_cam_post_ext(mg_cam_post p) { return p == MG_POST_OPENSBP ? "sbp" : "nc"; }

mg_cam_opts mg_cam_opts_default(void)
{
    return (mg_cam_opts){
        .tool = mg_cam_tool_default(), .post = MG_POST_GRBL, .conventional = false,
        .safe_height = 5.0, .clearance = 1.0, .through_allowance = 0.5, .ramp_angle = 3.0,
        .max_ramp_laps = 20, .rapid_rate = 5000.0, .key = 0.0, .part = -1, .pictures = true,
    };
}
