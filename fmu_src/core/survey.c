#include "survey.h"
#include "survey_limits.h"
#include "wellb_survey.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double DEG = 3.14159265358979323846 / 180.0;

static int survey_alloc(DsSurvey *s, int n, const DsAllocator *al)
{
    s->n = n;
    s->md = al->calloc_fn((size_t)n * 3, sizeof(double));
    if (!s->md) {
        s->n = 0;
        return -1;
    }
    s->inc = s->md + n;
    s->azi = s->md + 2 * n;
    return 0;
}

void ds_survey_free(DsSurvey *s, const DsAllocator *al)
{
    if (s->md) al->free_fn(s->md);
    memset(s, 0, sizeof(*s));
}

int ds_survey_builtin_wellb(DsSurvey *s, const DsAllocator *al, char *err, size_t errlen)
{
    /* The stations of resources/WellB.csv (wellb_survey.h is generated from it). */
    if (survey_alloc(s, WELLB_N_STATIONS, al) != 0) {
        snprintf(err, errlen, "out of memory for the built-in survey");
        return -1;
    }
    for (int i = 0; i < WELLB_N_STATIONS; i++) {
        s->md[i] = WELLB_MD[i];
        s->inc[i] = WELLB_INC_DEG[i] * DEG;
        s->azi[i] = WELLB_AZI_DEG[i] * DEG;
    }
    return 0;
}

/* The survey file's rules and limits are harness/survey_file.py's (its docstring), written into
 * survey_limits.h by fmu_src/gen_survey.py; the messages are the same word for word. */

static int is_separator(char c) { return c != '\0' && strchr(DS_SURVEY_SEPARATORS, c) != NULL; }

/* Length of the decimal number at p ([+-]digits[.digits][e[+-]digits], or .digits), 0 if none. */
static size_t decimal_length(const char *p)
{
    const char *q = p;
    int digits = 0;
    if (*q == '+' || *q == '-') q++;
    while (isdigit((unsigned char)*q)) q++, digits++;
    if (*q == '.') {
        q++;
        while (isdigit((unsigned char)*q)) q++, digits++;
    }
    if (!digits) return 0;
    if (*q == 'e' || *q == 'E') {
        const char *e = q + 1;
        if (*e == '+' || *e == '-') e++;
        if (isdigit((unsigned char)*e)) {
            while (isdigit((unsigned char)*e)) e++;
            q = e;
        }
    }
    return (size_t)(q - p);
}

/* The fields of a station line (up to its end or '\n'). Returns how many there are, the first 3
 * in v; or -1 with the first field that is not a decimal number in *bad, *bad_len. */
static int parse_row(const char *line, double v[3], const char **bad, int *bad_len)
{
    int count = 0;
    const char *p = line;
    for (;;) {
        while (is_separator(*p)) p++;
        if (*p == '\0' || *p == '\n') break;
        size_t len = 0;
        while (p[len] && p[len] != '\n' && !is_separator(p[len])) len++;
        if (decimal_length(p) != len) {
            *bad = p;
            *bad_len = len > 40 ? 40 : (int)len;
            return -1;
        }
        if (count < 3) v[count] = strtod(p, NULL); /* overflow gives +-HUGE_VAL: not finite */
        count++;
        p += len;
    }
    return count;
}

static int in_list(const char *word, size_t len, const char *const list[])
{
    for (int i = 0; list[i]; i++) {
        size_t n = strlen(list[i]);
        if (n != len) continue;
        size_t k = 0;
        while (k < n && tolower((unsigned char)word[k]) == tolower((unsigned char)list[i][k])) k++;
        if (k == n) return 1;
    }
    return 0;
}

/* A header's units (harness.survey_file.header_problem): 0 if they are right, else -1 and the
 * message in msg. */
static int header_problem(const char *line, char *msg, size_t n)
{
    static const char *const md_units[] = DS_SURVEY_MD_UNITS;
    static const char *const angle_units[] = DS_SURVEY_ANGLE_UNITS;
    static const char *const foreign[] = DS_SURVEY_FOREIGN_UNITS;
    static const char *const what[] = {"MD", "inclination", "azimuth"};
    int k = 0;
    for (const char *p = line; *p && k < 3; p++) {
        if (*p != '[' && *p != '(') continue;
        const char *close = strpbrk(p + 1, "])");
        if (!close) continue;
        const char *a = p + 1, *b = close;
        while (a < b && (*a == ' ' || *a == '\t')) a++;
        while (b > a && (b[-1] == ' ' || b[-1] == '\t')) b--;
        while (b > a && b[-1] == '.') b--;
        if (!in_list(a, (size_t)(b - a), k == 0 ? md_units : angle_units)) {
            char unit[48];
            size_t len = (size_t)(b - a) < sizeof unit - 1 ? (size_t)(b - a) : sizeof unit - 1;
            for (size_t i = 0; i < len; i++) unit[i] = (char)tolower((unsigned char)a[i]);
            unit[len] = '\0';
            snprintf(msg, n, "the header gives %s in '%s'; the survey is read as %s: convert the "
                     "file", what[k], unit, DS_SURVEY_COLUMNS);
            return -1;
        }
        k++;
        p = close;
    }
    for (const char *p = line; *p;) {
        if (!isalpha((unsigned char)*p)) {
            p++;
            continue;
        }
        const char *w = p;
        while (isalpha((unsigned char)*p)) p++;
        if (in_list(w, (size_t)(p - w), foreign)) {
            snprintf(msg, n, "the header names the unit '%.*s'; the survey is read as %s: "
                     "convert the file", (int)(p - w), w, DS_SURVEY_COLUMNS);
            return -1;
        }
    }
    return 0;
}

/* One station line's rules; 0 if it holds, else -1 with the message in err. */
static int check_station(const char *p, double v[3], const char *where, char *err,
                         size_t errlen)
{
    const char *bad = NULL;
    int bad_len = 0;
    const int k = parse_row(p, v, &bad, &bad_len);
    if (k < 0) {
        snprintf(err, errlen, "%s: '%.*s' is not a decimal number (%s; e.g. 1120 or 1.12e3)",
                 where, bad_len, bad, DS_SURVEY_COLUMNS);
        return -1;
    }
    if (k != 3) {
        snprintf(err, errlen, "%s: expected 3 numbers (%s), got %d", where, DS_SURVEY_COLUMNS, k);
        return -1;
    }
    for (int j = 0; j < 3; j++) {
        if (!isfinite(v[j])) {
            const char *f = p;
            for (int i = 0; i <= j; i++) { /* the j-th field's text */
                while (is_separator(*f)) f++;
                if (i < j) f += decimal_length(f);
            }
            snprintf(err, errlen, "%s: value %.*s is not finite", where, (int)decimal_length(f),
                     f);
            return -1;
        }
    }
    if (v[0] < DS_SURVEY_MD_MIN) {
        snprintf(err, errlen, "%s: MD %g m is below the minimum %g", where, v[0],
                 DS_SURVEY_MD_MIN);
        return -1;
    }
    if (v[1] < DS_SURVEY_INC_MIN || v[1] > DS_SURVEY_INC_MAX) {
        snprintf(err, errlen, "%s: inclination %g deg is outside [%g, %g]", where, v[1],
                 DS_SURVEY_INC_MIN, DS_SURVEY_INC_MAX);
        return -1;
    }
    return 0;
}

int ds_survey_read_csv(DsSurvey *s, const char *path, const DsAllocator *al, char *err,
                       size_t errlen)
{
    memset(s, 0, sizeof(*s));
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "surveyFile: cannot open '%s' (%s)", path, strerror(errno));
        return -1;
    }
    int cap = 64, n = 0, lineno = 0, header_seen = 0;
    double *rows = malloc((size_t)cap * 3 * sizeof(double));
    char line[DS_SURVEY_MAX_LINE + 2], where[600];
    int rc = -1;
    if (!rows) {
        snprintf(err, errlen, "surveyFile: out of memory reading '%s'", path);
        goto done;
    }
    while (fgets(line, sizeof line, f)) {
        lineno++;
        snprintf(where, sizeof where, "surveyFile: '%s' line %d", path, lineno);
        size_t len = strlen(line);
        if (len == sizeof line - 1 && line[len - 1] != '\n' && !feof(f)) {
            snprintf(err, errlen, "%s is longer than %d characters", where, DS_SURVEY_MAX_LINE);
            goto done;
        }
        char *p = line;
        if (lineno == 1 && strncmp(p, "\xEF\xBB\xBF", 3) == 0) p += 3; /* a UTF-8 BOM */
        while (isspace((unsigned char)*p)) p++;
        if (*p == '\0' || *p == '#') continue;
        if (n == 0 && !header_seen && (isalpha((unsigned char)*p) || *p == '"' || *p == '\'')) {
            header_seen = 1; /* one header line before the data */
            char msg[400];
            if (header_problem(p, msg, sizeof msg) != 0) {
                snprintf(err, errlen, "%s: %s", where, msg);
                goto done;
            }
            continue;
        }
        double v[3];
        if (check_station(p, v, where, err, errlen) != 0) goto done;
        if (n > 0 && !(v[0] > rows[3 * (n - 1)])) {
            snprintf(err, errlen, "%s: MD %g m does not increase (previous %g m)", where, v[0],
                     rows[3 * (n - 1)]);
            goto done;
        }
        if (n == DS_SURVEY_MAX_STATIONS) {
            snprintf(err, errlen, "surveyFile: '%s' has more than %d stations", path,
                     DS_SURVEY_MAX_STATIONS);
            goto done;
        }
        if (n == cap) {
            cap *= 2;
            double *grown = realloc(rows, (size_t)cap * 3 * sizeof(double));
            if (!grown) {
                snprintf(err, errlen, "surveyFile: out of memory reading '%s'", path);
                goto done;
            }
            rows = grown;
        }
        memcpy(rows + 3 * n, v, sizeof v);
        n++;
    }
    if (ferror(f)) {
        snprintf(err, errlen, "surveyFile: error reading '%s'", path);
        goto done;
    }
    if (n < 2) {
        snprintf(err, errlen, "surveyFile: '%s' has %d stations; at least 2 are needed", path, n);
        goto done;
    }
    if (survey_alloc(s, n, al) != 0) {
        snprintf(err, errlen, "surveyFile: out of memory reading '%s'", path);
        goto done;
    }
    for (int i = 0; i < n; i++) {
        s->md[i] = rows[3 * i];
        s->inc[i] = rows[3 * i + 1] * DEG;
        s->azi[i] = rows[3 * i + 2] * DEG;
    }
    rc = 0;
done:
    free(rows);
    fclose(f);
    return rc;
}

static void tangent(double inc, double azi, double t[3])
{
    t[0] = sin(inc) * cos(azi);
    t[1] = sin(inc) * sin(azi);
    t[2] = cos(inc);
}

DsSurveyPoint ds_survey_eval(const DsSurvey *s, double md)
{
    DsSurveyPoint p = {s->inc[0], s->azi[0], 0.0, 0.0};
    if (md <= s->md[0]) return p;
    int lo = 0, hi = s->n - 1;
    if (md >= s->md[hi]) {
        lo = hi - 1;
    } else {
        while (hi - lo > 1) {
            int mid = (lo + hi) / 2;
            if (s->md[mid] <= md) lo = mid;
            else hi = mid;
        }
    }
    hi = lo + 1;
    double t1[3], t2[3];
    tangent(s->inc[lo], s->azi[lo], t1);
    tangent(s->inc[hi], s->azi[hi], t2);
    double dmd = s->md[hi] - s->md[lo];
    double f = (md - s->md[lo]) / dmd;
    double dot = t1[0] * t2[0] + t1[1] * t2[1] + t1[2] * t2[2];
    if (dot > 1.0) dot = 1.0;
    if (dot < -1.0) dot = -1.0;
    double beta = acos(dot); /* dogleg angle of the interval */
    double t[3], dt[3];
    if (beta < 1e-12) {
        for (int j = 0; j < 3; j++) {
            t[j] = t1[j];
            dt[j] = 0.0;
        }
    } else {
        double sb = sin(beta);
        double w1 = sin((1.0 - f) * beta) / sb, w2 = sin(f * beta) / sb;
        double d1 = -cos((1.0 - f) * beta) * beta / (sb * dmd);
        double d2 = cos(f * beta) * beta / (sb * dmd);
        for (int j = 0; j < 3; j++) {
            t[j] = w1 * t1[j] + w2 * t2[j];
            dt[j] = d1 * t1[j] + d2 * t2[j];
        }
    }
    double h = sqrt(t[0] * t[0] + t[1] * t[1]); /* sin(inc) */
    p.inc = atan2(h, t[2]);
    if (h > 1e-12) {
        p.azi = atan2(t[1], t[0]);
        double dsin = (t[0] * dt[0] + t[1] * dt[1]) / h; /* d(sin inc)/ds */
        p.dinc_ds = cos(p.inc) * dsin - sin(p.inc) * dt[2];
        p.dazi_ds_sin_inc = (t[0] * dt[1] - t[1] * dt[0]) / h;
    } else {
        /* Vertical: the whole curvature is a change of inclination. */
        p.azi = s->azi[lo];
        p.dinc_ds = sqrt(dt[0] * dt[0] + dt[1] * dt[1]);
        p.dazi_ds_sin_inc = 0.0;
    }
    return p;
}
