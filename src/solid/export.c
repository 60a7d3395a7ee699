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
    mg_status st = mg_make_dirs(dir, err);
    if (st != MG_OK)
        return st;
    size_t np = s->nparts;
    mg_mesh *meshes = calloc(np ? np : 1, sizeof *meshes);
    mg_mesh_file *out = calloc(np ? np : 1, sizeof *out);
    const char **names = calloc(np ? np : 1, sizeof *names);
    if (!meshes || !out || !names) {
        free(meshes);
        free(out);
        free(names);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    size_t nout = 0;
    for (size_t i = 0; i < np && st == MG_OK; i++) {
        const mg_eval_part *p = &s->parts[i];
        names[i] = p->src->name ? p->src->name : "part";
        double t0 = now_s();
        st = mg_eval_part_mesh(p, o, &meshes[i], NULL, err);
        if (st != MG_OK)
            break;
        double t1 = now_s();
        mg_mesh_check ck;
        mg_mesh_validate(&meshes[i], &ck);
        double exact;
        st = mg_eval_part_volume(p, -1, &exact, NULL, err);
        if (st != MG_OK)
            break;
        if (tmf) {
            out[0].exact_volume += exact;
            if (nout == 0) {
                nout = 1;
                out[0].part = NULL;
            }
            out[0].triangles += meshes[i].nt;
            out[0].volume += ck.volume;
            out[0].closed = (i == 0 ? true : out[0].closed) && ck.ok;
            out[0].seconds += t1 - t0;
            continue;
        }
        char *sn = safe_name(names[i]);
        size_t len = strlen(dir) + (sn ? strlen(sn) : 0) + 8;
        char *path = malloc(len);
        if (!sn || !path) {
            free(sn);
            free(path);
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            break;
        }
        snprintf(path, len, "%s/%s.%s", dir, sn, stl ? "stl" : "obj");
        free(sn);
        st = stl ? mg_mesh_write_stl(&meshes[i], names[i], path, err)
                 : mg_mesh_write_obj(&meshes[i], names[i], path, err);
        out[nout].path = path;
        out[nout].part = mg_strdup(names[i]);
        out[nout].triangles = meshes[i].nt;
        out[nout].volume = ck.volume;
        out[nout].exact_volume = exact;
        out[nout].closed = ck.ok;
        out[nout].seconds = t1 - t0;
        nout++;
        mg_mesh_free(&meshes[i]);
    }
    if (st == MG_OK && tmf) {
        char *sn = safe_name(stem ? stem : "joint");
        size_t len = strlen(dir) + (sn ? strlen(sn) : 0) + 8;
        char *path = malloc(len);
        if (!sn || !path) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            free(path);
        } else {
            snprintf(path, len, "%s/%s.3mf", dir, sn);
            const mg_mesh **mp = malloc((np ? np : 1) * sizeof *mp);
            if (!mp) {
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                free(path);
            } else {
                for (size_t i = 0; i < np; i++)
                    mp[i] = &meshes[i];
                st = mg_mesh_write_3mf(mp, names, np, path, err);
                free(mp);
                if (nout == 0) {
                    nout = 1;
                    out[0].closed = true;
                }
                out[0].path = path;
            }
        }
        free(sn);
    }
    for (size_t i = 0; i < np; i++)
        mg_mesh_free(&meshes[i]);
    free(meshes);
    free(names);
    if (st != MG_OK) {
        mg_mesh_files_free(out, nout);
        return st;
    }
    *files = out;
    *nfiles = nout;
    return MG_OK;
}
