/* Writing the meshes of a whole joint into a directory. */
#include "migumi/solid.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

mg_status mg_make_dirs(const char *dir, mg_error *err)
{
    size_t n = strlen(dir);
    char *p = malloc(n + 1);
    if (!p)
        return mg_fail(err, MG_ERR_NOMEM, dir, 0, 0, "out of memory");
    memcpy(p, dir, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (p[i] == '/' || p[i] == '\0') {
            char c = p[i];
            p[i] = '\0';
            if (mkdir(p, 0777) != 0 && errno != EEXIST) {
                mg_status st = mg_fail(err, MG_ERR_IO, dir, 0, 0, "cannot create directory: %s", strerror(errno));
                free(p);
                return st;
            }
            p[i] = c;
        }
    }
    free(p);
    struct stat sb;
    if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return mg_fail(err, MG_ERR_IO, dir, 0, 0, "not a directory");
    return MG_OK;
}

static char *safe_name(const char *s)
{
    size_t n = s ? strlen(s) : 0;
    char *o = malloc(n + 5);
    if (!o)
        return NULL;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '-' || c == '_' || (c == '.' && k > 0);
        o[k++] = ok ? c : '_';
    }
    if (k == 0) {
        memcpy(o, "part", 5);
        return o;
    }
    o[k] = '\0';
    return o;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void mg_mesh_files_free(mg_mesh_file *f, size_t n)
{
    if (!f)
        return;
    for (size_t i = 0; i < n; i++) {
        free(f[i].path);
        free(f[i].part);
    }
    free(f);
}

/* "dir/name.ext" for a part or the joint, or NULL when out of memory. */
static char *out_path(const char *dir, const char *name, const char *ext)
{
    char *sn = safe_name(name);
    size_t len = strlen(dir) + (sn ? strlen(sn) : 0) + strlen(ext) + 3;
    char *path = sn ? malloc(len) : NULL;
    if (path)
        snprintf(path, len, "%s/%s.%s", dir, sn, ext);
    free(sn);
    return path;
}

/* Mesh every part (nothing is written yet, so a part that fails or meshes to nothing
 * leaves the directory as it was). */
static mg_status mesh_parts(const mg_eval *s, const mg_mesh_opts *o, mg_mesh *meshes,
                            mg_mesh_check *ck, double *secs, double *exact, const char **names, mg_error *err)
{
    for (size_t i = 0; i < s->nparts; i++) {
        const mg_eval_part *p = &s->parts[i];
        names[i] = p->src->name ? p->src->name : "part";
        double t0 = now_s();
        mg_status st = mg_eval_part_mesh(p, o, &meshes[i], NULL, err);
        if (st != MG_OK)
            return st;
        secs[i] = now_s() - t0;
        if (meshes[i].nt == 0)
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0,
                           "part '%s' meshes to nothing: its cuts leave no material of the stock "
                           "(no file written)", names[i]);
        mg_mesh_validate(&meshes[i], &ck[i]);
        st = mg_eval_part_volume(p, -1, &exact[i], NULL, err);
        if (st != MG_OK)
            return st;
    }
    return MG_OK;
}

/* One file per part, each written atomically. When one fails, the error says which files
 * this call had already written (they are complete; the failed one is not there). */
static mg_status write_per_part(const mg_mesh *meshes, const mg_mesh_check *ck, const double *secs,
                                const double *exact, const char **names, size_t np, bool stl, const char *dir,
                                mg_mesh_file *out, size_t *nout, mg_error *err)
{
    for (size_t i = 0; i < np; i++) {
        char *path = out_path(dir, names[i], stl ? "stl" : "obj");
        if (!path)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        mg_status st = stl ? mg_mesh_write_stl(&meshes[i], names[i], path, err)
                           : mg_mesh_write_obj(&meshes[i], names[i], path, err);
        if (st != MG_OK) {
            free(path);
            if (err && i > 0) {
                size_t l = strlen(err->msg);
                snprintf(err->msg + l, sizeof err->msg - l, " (already written:");
                for (size_t k = 0; k < i; k++) {
                    l = strlen(err->msg);
                    snprintf(err->msg + l, sizeof err->msg - l, " %s", out[k].path);
                }
                l = strlen(err->msg);
                snprintf(err->msg + l, sizeof err->msg - l, ")");
            }
            return st;
        }
        out[i] = (mg_mesh_file){.path = path, .part = mg_strdup(names[i]), .triangles = meshes[i].nt,
                                .volume = ck[i].volume, .exact_volume = exact[i], .closed = ck[i].ok,
                                .seconds = secs[i]};
        *nout = i + 1;
    }
    return MG_OK;
}

/* One 3MF file holding every part. */
static mg_status write_joint_3mf(const mg_mesh *meshes, const mg_mesh_check *ck, const double *secs,
                                 const double *exact, const char **names, size_t np, const char *dir, const char *stem,
                                 mg_mesh_file *out, size_t *nout, mg_error *err)
{
    char *path = out_path(dir, stem ? stem : "joint", "3mf");
    const mg_mesh **mp = malloc((np ? np : 1) * sizeof *mp);
    if (!path || !mp) {
        free(path);
        free(mp);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    out[0] = (mg_mesh_file){.path = path, .closed = true};
    for (size_t i = 0; i < np; i++) {
        mp[i] = &meshes[i];
        out[0].triangles += meshes[i].nt;
        out[0].volume += ck[i].volume;
        out[0].exact_volume += exact[i];
        out[0].closed = out[0].closed && ck[i].ok;
        out[0].seconds += secs[i];
    }
    *nout = 1;
    mg_status st = mg_mesh_write_3mf(mp, names, np, path, err);
    free(mp);
    return st;
}

mg_status mg_mesh_write_parts(const mg_eval *s, const mg_mesh_opts *o, const char *format,
                                const char *dir, const char *stem, mg_mesh_file **files,
                                size_t *nfiles, mg_error *err)
{
    *files = NULL;
    *nfiles = 0;
    bool stl = strcmp(format, "stl") == 0, obj = strcmp(format, "obj") == 0,
         tmf = strcmp(format, "3mf") == 0;
    if (!stl && !obj && !tmf)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "unknown mesh format '%s' (stl, obj or 3mf)", format);
    size_t np = s->nparts, n1 = np ? np : 1;
    mg_mesh *meshes = calloc(n1, sizeof *meshes);
    mg_mesh_check *ck = calloc(n1, sizeof *ck);
    double *secs = calloc(n1, sizeof *secs), *exact = calloc(n1, sizeof *exact);
    mg_mesh_file *out = calloc(n1, sizeof *out);
    const char **names = calloc(n1, sizeof *names);
    size_t nout = 0;
    mg_status st = MG_OK;
    if (!meshes || !ck || !secs || !exact || !out || !names)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    if (st == MG_OK)
        st = mesh_parts(s, o, meshes, ck, secs, exact, names, err);
    if (st == MG_OK)
        st = mg_make_dirs(dir, err);
    if (st == MG_OK && tmf)
        st = write_joint_3mf(meshes, ck, secs, exact, names, np, dir, stem, out, &nout, err);
    else if (st == MG_OK)
        st = write_per_part(meshes, ck, secs, exact, names, np, stl, dir, out, &nout, err);
    for (size_t i = 0; meshes && i < np; i++)
        mg_mesh_free(&meshes[i]);
    free(meshes);
    free(ck);
    free(secs);
    free(exact);
    free(names);
    if (st != MG_OK) {
        mg_mesh_files_free(out, nout);
        return st;
    }
    *files = out;
    *nfiles = nout;
    return MG_OK;
}
