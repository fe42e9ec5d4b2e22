/**
 * @file export_fhir.c
 * @brief A prediction as an HL7 FHIR R4 Bundle (type collection): the
 *        project's CodeSystem, one DiagnosticReport, one Observation per
 *        series with valueSampledData.
 *
 * Each Observation's valueSampledData has origin 0 in the series' UCUM unit,
 * period = milliseconds between samples (R4: SampledData.period is in ms),
 * dimensions 1 and data = the samples, space-separated, 4 decimals (factor
 * 1). Sample 0 is left heel strike; signs are the API's clinical ones
 * (gp_zhao.h). Codes come from GP_EXPORT_FHIR_CODESYSTEM, whose CodeSystem
 * resource is in the Bundle (no LOINC codes exist for these waveforms).
 * Resources are linked by urn:uuid fullUrls derived from the request (so a
 * Bundle is reproducible for the same request, patient and instant).
 *
 * Prediction bands (models with gp_gait_result.band_level > 0): each
 * Observation carries two `component`s, the band's lower and upper edge,
 * each a valueSampledData like the value's (codes "<series>-band-lower" /
 * "-upper"). Components, not referenceRange: R4's referenceRange holds one
 * low/high Quantity for the whole value, which cannot follow a waveform
 * sample by sample; Observation.component.value[x] may be SampledData.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "export_internal.h"
#include "gp_units.h"

#define FHIR_DECIMALS 4
#define UCUM "http://unitsofmeasure.org"
/* most series a Bundle carries: 8 per side (the ankle angle where the
 * model predicts it) and the two totals */
#define N_SERIES_MAX (2 * GP_GAIT_SIDE_SERIES + 2)
#define GP_SEED_LEN 900

enum kind { K_ANGLE, K_MOMENT, K_FORCE };

static const struct base_def {
    const char *code, *display, *sign;
    enum kind kind;
} BASE[GP_GAIT_SIDE_SERIES] = {
    {"hip-flexion-angle", "hip flexion angle",
     "flexion positive (zhao2026: thigh from vertical; reference: thigh from pelvis)", K_ANGLE},
    {"knee-flexion-angle", "knee flexion angle", "flexion positive", K_ANGLE},
    {"hip-extensor-moment", "hip extensor moment", "internal extensor moment positive",
     K_MOMENT},
    {"knee-extensor-moment", "knee extensor moment", "internal extensor moment positive",
     K_MOMENT},
    {"ankle-plantarflexor-moment", "ankle plantarflexor moment",
     "internal plantarflexor moment positive", K_MOMENT},
    {"grf-vertical", "vertical ground reaction force", "up positive", K_FORCE},
    {"grf-anterior", "anterior-posterior ground reaction force",
     "forward (propulsive) positive", K_FORCE},
    {"ankle-dorsiflexion-angle", "ankle dorsiflexion angle", "dorsiflexion positive", K_ANGLE},
};

/** Series per side in this result (gp_gait.h order; the ankle last). */
static int per_side(const gp_zhao_result *r)
{
    return r->has_ankle ? GP_GAIT_SIDE_SERIES : GP_ZHAO_SIDE_SERIES;
}

/** Series in the Bundle. */
static int n_series(const gp_zhao_result *r)
{
    return 2 * per_side(r) + 2;
}

/** One series of the Bundle: the sides (left first), then the two totals;
 *  lo and hi its band (NULL without one). */
typedef struct series {
    char code[48], display[96];
    const char *sign;
    enum kind kind;
    const double *v, *lo, *hi;
} series;

static series series_at(const gp_zhao_result *r, int idx)
{
    series s;
    memset(&s, 0, sizeof s);
    const int ns = per_side(r), band = r->band_level > 0.0;
    if (idx < 2 * ns) {
        int side = idx / ns, i = idx % ns;
        const gp_zhao_side *sd = side ? &r->right : &r->left;
        const char *name = side ? "right" : "left";
        snprintf(s.code, sizeof s.code, "%s-%s", name, BASE[i].code);
        snprintf(s.display, sizeof s.display, "%s %s, predicted", side ? "Right" : "Left",
                 BASE[i].display);
        s.sign = BASE[i].sign;
        s.kind = BASE[i].kind;
        s.v = gp_gait_side_series(sd, (size_t)i);
        s.lo = band ? sd->lower[i] : NULL;
        s.hi = band ? sd->upper[i] : NULL;
    } else {
        const int t = idx - 2 * ns; /* 0 vertical, 1 anterior */
        int i = t == 0 ? GP_GAIT_GRF_VERTICAL : GP_GAIT_GRF_ANTERIOR;
        snprintf(s.code, sizeof s.code, "total-%s", BASE[i].code);
        snprintf(s.display, sizeof s.display, "Total (both feet) %s, predicted",
                 BASE[i].display);
        s.sign = BASE[i].sign;
        s.kind = K_FORCE;
        s.v = t == 0 ? r->grf_total_vertical_N : r->grf_total_anterior_N;
        s.lo = band ? r->total_lower[t] : NULL;
        s.hi = band ? r->total_upper[t] : NULL;
    }
    return s;
}

static void units_of(enum kind k, int body_mass, const char **unit, const char **code)
{
    switch (k) {
    case K_ANGLE: *unit = "deg"; *code = "deg"; break;
    case K_MOMENT:
        *unit = body_mass ? "N.m/kg" : "N.m";
        *code = body_mass ? "N.m/kg" : "N.m";
        break;
    default:
        *unit = body_mass ? "%BW" : "N";
        *code = body_mass ? "%{BW}" : "N";
        break;
    }
}

static double convert(enum kind k, int body_mass, double v, double mass)
{
    switch (k) {
    case K_ANGLE: return gp_rad_to_deg(v);
    case K_MOMENT: return body_mass ? gp_moment_per_kg(v, mass) : v;
    default: return body_mass ? gp_force_to_percent_bw(v, mass) : v;
    }
}

/** A JSON string; the inputs here are ASCII we made or validated, but escape anyway. */
static void put_str(gp_strbuf *b, const char *s)
{
    gp_strbuf_put(b, "\"");
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\')
            gp_strbuf_printf(b, "\\%c", *p);
        else if (*p < 0x20 || *p >= 0x7f)
            gp_strbuf_printf(b, "\\u%04x", *p);
        else {
            char c[2] = {(char)*p, 0};
            gp_strbuf_put(b, c);
        }
    }
    gp_strbuf_put(b, "\"");
}

/** splitmix64's finaliser: FNV-1a of strings that differ at the end is
 *  correlated in its low bits; this spreads every input bit. */
static uint64_t mix(uint64_t z)
{
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

/** A urn:uuid (RFC 9562 version 8, i.e. derived, not random) from seed and index. */
static void make_uuid(const char *seed, int idx, char out[46])
{
    char buf[GP_SEED_LEN + 16];
    snprintf(buf, sizeof buf, "%s#%d#a", seed, idx);
    uint64_t hi = mix(gp_api_hash(buf));
    snprintf(buf, sizeof buf, "%s#%d#b", seed, idx);
    uint64_t lo = mix(gp_api_hash(buf) ^ UINT64_C(0x9e3779b97f4a7c15));
    hi = (hi & ~UINT64_C(0xF000)) | UINT64_C(0x8000);               /* version 8 */
    lo = (lo & ~(UINT64_C(3) << 62)) | (UINT64_C(2) << 62);         /* variant 10 */
    snprintf(out, 46, "urn:uuid:%08x-%04x-%04x-%04x-%012llx", (unsigned)(hi >> 32),
             (unsigned)((hi >> 16) & 0xFFFF), (unsigned)(hi & 0xFFFF),
             (unsigned)(lo >> 48), (unsigned long long)(lo & UINT64_C(0xFFFFFFFFFFFF)));
}

static void put_coding(gp_strbuf *b, const char *code, const char *display)
{
    gp_strbuf_put(b, "{\"coding\":[{\"system\":\"" GP_EXPORT_FHIR_CODESYSTEM "\",\"code\":");
    put_str(b, code);
    gp_strbuf_put(b, ",\"display\":");
    put_str(b, display);
    gp_strbuf_put(b, "}],\"text\":");
    put_str(b, display);
    gp_strbuf_put(b, "}");
}

static void put_subject_issued(gp_strbuf *b, const gp_export_request *ex, const char *issued)
{
    if (ex->patient_reference[0] != '\0') {
        gp_strbuf_put(b, ",\"subject\":{\"reference\":");
        put_str(b, ex->patient_reference);
        gp_strbuf_put(b, "}");
    }
    gp_strbuf_put(b, ",\"issued\":");
    put_str(b, issued);
}

static const char *length_unit_name(gp_api_length_unit u)
{
    return u == GP_API_LEN_CM ? "cm" : u == GP_API_LEN_IN ? "in" : "m";
}

/** A SampledData object of n samples of v (SI) in the series' unit. */
static void put_sampled(gp_strbuf *b, const char *unit, const char *code, double period_ms,
                        const double *v, size_t n, enum kind kind, int body_mass, double mass)
{
    gp_strbuf_put(b, "{\"origin\":{\"value\":0,\"unit\":");
    put_str(b, unit);
    gp_strbuf_put(b, ",\"system\":\"" UCUM "\",\"code\":");
    put_str(b, code);
    gp_strbuf_put(b, "},\"period\":");
    gp_xbuf_num(b, period_ms, 12, 0);
    gp_strbuf_put(b, ",\"dimensions\":1,\"data\":\"");
    for (size_t k = 0; k < n; k++) {
        if (k)
            gp_strbuf_put(b, " ");
        gp_xbuf_num(b, convert(kind, body_mass, v[k], mass), FHIR_DECIMALS, 1);
    }
    gp_strbuf_put(b, "\"}");
}

void gp_export_render_fhir(gp_strbuf *b, const gp_api_request *req, const gp_export_request *ex,
                           const gp_zhao_result *r)
{
    const int body_mass = req->normalisation == GP_API_NORM_BODY_MASS;
    const double mass = req->input.body_mass_kg;
    const gp_model *m = gp_model_get(req->model);
    const char *variant = m->takes_zhao_options ? gp_zhao_variant_name(req->options.variant) : "-";
    if (variant == NULL)
        variant = "unknown";
    const char *issued = ex->issued[0] != '\0' ? ex->issued : "1970-01-01T00:00:00Z";
    const size_t n = r->samples;
    const int N_SERIES = n_series(r);
    static const char *const EDGE[2] = {"lower", "upper"};

    char key[512], seed[GP_SEED_LEN];
    if (gp_api_cache_key(req, GP_API_FORMAT_JSON, NULL, key, sizeof key) != GP_OK)
        key[0] = '\0';
    snprintf(seed, sizeof seed, "%s|%s|%s", key, issued, ex->patient_reference);
    char uuid[N_SERIES_MAX + 3][46]; /* series, report, bundle, code system */
    for (int i = 0; i < N_SERIES + 3; i++)
        make_uuid(seed, i, uuid[i]);

    gp_strbuf_put(b, "{\"resourceType\":\"Bundle\",\"identifier\":{\"system\":\"urn:ietf:rfc:3986\","
                   "\"value\":");
    put_str(b, uuid[N_SERIES + 1]);
    gp_strbuf_put(b, "},\"type\":\"collection\",\"timestamp\":");
    put_str(b, issued);
    gp_strbuf_put(b, ",\"entry\":[");

    /* 1. the CodeSystem of the series and of the report */
    gp_strbuf_put(b, "{\"fullUrl\":");
    put_str(b, uuid[N_SERIES + 2]);
    gp_strbuf_put(b, ",\"resource\":{"
                   "\"resourceType\":\"CodeSystem\",\"url\":\"" GP_EXPORT_FHIR_CODESYSTEM "\","
                   "\"version\":\"" GP_API_VERSION "\",\"name\":\"GaitpredictGaitSeries\","
                   "\"title\":\"gaitpredict predicted gait-cycle series\",\"status\":\"active\","
                   "\"experimental\":false,\"description\":\"Codes of the waveforms that "
                   "gaitpredict predicts over one gait cycle (no LOINC codes exist for them).\","
                   "\"caseSensitive\":true,\"content\":\"complete\",\"concept\":["
                   "{\"code\":\"gait-cycle-prediction\",\"display\":\"Predicted healthy gait "
                   "cycle\"}");
    for (int i = 0; i < N_SERIES; i++) {
        series s = series_at(r, i);
        gp_strbuf_put(b, ",{\"code\":");
        put_str(b, s.code);
        gp_strbuf_put(b, ",\"display\":");
        put_str(b, s.display);
        gp_strbuf_put(b, "}");
        for (int e = 0; e < 2 && s.lo != NULL; e++) {
            char c[64], d[160];
            snprintf(c, sizeof c, "%s-band-%s", s.code, EDGE[e]);
            snprintf(d, sizeof d, "%s, %s edge of the %.0f %% prediction band", s.display, EDGE[e],
                     100.0 * r->band_level);
            gp_strbuf_put(b, ",{\"code\":");
            put_str(b, c);
            gp_strbuf_put(b, ",\"display\":");
            put_str(b, d);
            gp_strbuf_put(b, "}");
        }
    }
    gp_strbuf_put(b, "]}}");

    /* 2. the report */
    char conclusion[640];
    snprintf(conclusion, sizeof conclusion,
             "Predicted healthy gait cycle (model %s %s, variant %s) for leg length %.6g %s, "
             "body mass %.6g %s, cadence %.6g %s; cycle period %.4f s; %zu samples from left "
             "heel strike (0 %%) to the next (100 %%); double support %.3g %% of the cycle "
             "each; right toe-off at %.3g %%, right heel strike at %.3g %%, left toe-off at "
             "%.3g %% of the cycle.%s",
             m->name, m->version, variant, req->leg_length_sent,
             length_unit_name(req->leg_length_unit), req->body_mass_sent,
             req->mass_unit == GP_API_MASS_LB ? "lb" : "kg", req->cadence_sent,
             req->cadence_unit == GP_API_CAD_STEPS_PER_MIN ? "steps/min" : "strides/s",
             r->cycle_period_s, n, 100.0 * r->events.right_toe_off,
             100.0 * r->events.right_toe_off, 100.0 * r->events.right_heel_strike,
             100.0 * r->events.left_toe_off,
             r->band_level > 0.0 ? " Each Observation's two components are the lower and "
                                   "upper edges of the model's pointwise prediction band."
                                 : "");
    gp_strbuf_put(b, ",{\"fullUrl\":");
    put_str(b, uuid[N_SERIES]);
    gp_strbuf_put(b, ",\"resource\":{\"resourceType\":\"DiagnosticReport\",\"status\":\"final\","
                   "\"code\":");
    put_coding(b, "gait-cycle-prediction", "Predicted healthy gait cycle");
    put_subject_issued(b, ex, issued);
    gp_strbuf_put(b, ",\"result\":[");
    for (int i = 0; i < N_SERIES; i++) {
        gp_strbuf_put(b, i ? ",{\"reference\":" : "{\"reference\":");
        put_str(b, uuid[i]);
        gp_strbuf_put(b, "}");
    }
    gp_strbuf_put(b, "],\"conclusion\":");
    put_str(b, conclusion);
    gp_strbuf_put(b, "}}");

    /* 3. one Observation per series (its band as two components) */
    const double period_ms = n > 1 ? 1000.0 * r->cycle_period_s / (double)(n - 1) : 0.0;
    char method[160];
    snprintf(method, sizeof method,
             "Predicted by %s %s (variant %s) from leg length, body mass and cadence",
             m->name, m->version, variant);
    for (int i = 0; i < N_SERIES && !b->failed; i++) {
        series s = series_at(r, i);
        const char *unit, *code;
        units_of(s.kind, body_mass, &unit, &code);
        gp_strbuf_put(b, ",{\"fullUrl\":");
        put_str(b, uuid[i]);
        gp_strbuf_put(b, ",\"resource\":{\"resourceType\":\"Observation\",\"status\":\"final\","
                       "\"code\":");
        put_coding(b, s.code, s.display);
        put_subject_issued(b, ex, issued);
        gp_strbuf_put(b, ",\"method\":{\"text\":");
        put_str(b, method);
        gp_strbuf_put(b, "},\"note\":[{\"text\":");
        char note[200];
        snprintf(note, sizeof note,
                 "Sign: %s. Sample 0 at left heel strike; samples %.9g ms apart.", s.sign,
                 period_ms);
        put_str(b, note);
        gp_strbuf_put(b, "}],\"valueSampledData\":");
        put_sampled(b, unit, code, period_ms, s.v, n, s.kind, body_mass, mass);
        if (s.lo != NULL) {
            gp_strbuf_put(b, ",\"component\":[");
            for (int e = 0; e < 2; e++) {
                char c[64], d[160];
                snprintf(c, sizeof c, "%s-band-%s", s.code, EDGE[e]);
                snprintf(d, sizeof d, "%s, %s edge of the %.0f %% prediction band", s.display,
                         EDGE[e], 100.0 * r->band_level);
                gp_strbuf_put(b, e ? ",{\"code\":" : "{\"code\":");
                put_coding(b, c, d);
                gp_strbuf_put(b, ",\"valueSampledData\":");
                put_sampled(b, unit, code, period_ms, e ? s.hi : s.lo, n, s.kind, body_mass, mass);
                gp_strbuf_put(b, "}");
            }
            gp_strbuf_put(b, "]");
        }
        gp_strbuf_put(b, "}}");
    }
    gp_strbuf_put(b, "]}\n");
}
