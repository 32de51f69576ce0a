/* A portable FMI 2.0 Co-Simulation conformance client for weirsph,
 * compiled against the official FMI 2.0 headers (fmpy ships them under
 * fmpy/c-code/) with gcc on Linux and MinGW-w64 for Windows; it loads the
 * FMU's library from an unzipped FMU folder (dlopen / LoadLibrary).
 *
 *   fmi2_client DIR life STEPS H [H_OVER_DX]
 *       life cycle of the default scene: outputs at t = 0 and after each of
 *       STEPS steps of H seconds, every Real as exact hex (%a form);
 *   fmi2_client DIR state N1 N2 H [H_OVER_DX] [SAVE_FILE]
 *       N1 steps, GetFMUstate + serialize (written to SAVE_FILE if given),
 *       N2 more steps; the state deserialized into a fresh instance and set
 *       back into the first one continue the same N2 steps bit-identically;
 *       prints the N2 continued steps;
 *   fmi2_client DIR restore FILE N2 H
 *       a state file (from `state`, maybe of another platform) deserialized
 *       into a fresh instance, N2 steps of H, printed as `state` does;
 *   fmi2_client DIR bad
 *       refused calls: wrong phase, bad arguments, past the stop time,
 *       corrupted and truncated states, the error phase;
 *   fmi2_client DIR random SEED SEQUENCES [BATCH]
 *       seeded random call sequences (valid and invalid calls), every
 *       return code checked against the state table encoded below; each
 *       batch runs in a child process with a time limit (Linux).
 *
 * DIR is the unzipped FMU (modelDescription.xml, binaries/, resources/).
 * Exit status 0 if every check passed, 1 otherwise. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "platform.h"

/* ---- the FMU's variables (value references of modelDescription.xml) ---- */
enum {
    VR_Q_IN = 0,
    VR_H_IN = 1,
    VR_FLUID_PARTICLES = 108,
    VR_SCENE = 200,
    VR_H_OVER_DX = 201,
    VR_THREADS = 203
};
static const fmi2ValueReference REAL_OUTPUTS[] = {100, 101, 102, 103, 104, 105, 106, 107, 109, 110, 111};
static const char *const REAL_OUTPUT_NAMES[] = {
    "weir_head",   "weir_discharge", "upstream_level", "outflow_discharge", "p_probe_1",    "p_probe_2",
    "p_probe_3",   "p_probe_4",      "fluid_volume",   "inflow_volume",     "outflow_volume"};
#define N_OUT (sizeof REAL_OUTPUTS / sizeof REAL_OUTPUTS[0])

/* The scene of issue #13's D5 test: fluid thrown at 40 m/s, the solver
 * fails within 0.5 s (the error phase). */
static const char BLOW_UP_SCENE[] =
    "name = \"blowup\"\n[resolution]\nreference_depth = 0.5\nh_over_dx = 10.0\n"
    "[time]\nt_end = 1.0\n[domain]\nx = [-0.1, 1.1]\nz = [-0.1, 0.8]\n"
    "[[fluid]]\nx = [0.0, 1.0]\nz = [0.0, 0.5]\nvelocity = [40.0, 0.0]\n"
    "[[wall]]\nx = [-1.0, 2.0]\nz = [-1.0, 0.0]\n[[wall]]\nx = [-1.0, 0.0]\nz = [-1.0, 0.75]\n"
    "[[wall]]\nx = [1.0, 2.0]\nz = [-1.0, 0.75]\n";

/* ---- the library ---- */
#define FMI2_FUNCTIONS(X)                                                                                    \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance) X(SetupExperiment)  \
    X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset) X(GetReal) X(GetInteger)     \
    X(GetBoolean) X(GetString) X(SetReal) X(SetInteger) X(SetBoolean) X(SetString) X(GetFMUstate)           \
    X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize) X(SerializeFMUstate) X(DeSerializeFMUstate)    \
    X(GetDirectionalDerivative) X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep)            \
    X(CancelStep) X(GetStatus) X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

typedef struct {
    void *lib;
#define X(name) fmi2##name##TYPE *name;
    FMI2_FUNCTIONS(X)
#undef X
} Api;

/* What the logger saw. */
typedef struct {
    int quiet;       /* 1: nothing to stderr */
    long errors;     /* messages with status fmi2Error or worse */
    char simd[32];   /* the SIMD path of the "initialized: ..." message */
    char last[2048]; /* the last message */
} Log;

typedef struct {
    const char *dir;
    char guid[128];
    char resources[4200];
    Api api;
    Log log;
    fmi2CallbackFunctions callbacks;
    long failures;
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    Log *log = (Log *)env;
    char text[2048];
    const char *p;
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    if (status >= fmi2Error) log->errors++;
    snprintf(log->last, sizeof log->last, "%s", text);
    if ((p = strstr(text, "SIMD path ")) != NULL) {
        size_t k = 0;
        p += strlen("SIMD path ");
        while (p[k] && p[k] != ' ' && p[k] != ',' && k + 1 < sizeof log->simd) {
            log->simd[k] = p[k];
            k++;
        }
        log->simd[k] = 0;
    }
    if (!log->quiet) fprintf(stderr, "  [%s %s %d] %s\n", name ? name : "?", category ? category : "?", (int)status, text);
}

static int check(Fmu *f, int ok, const char *what) {
    if (!ok) {
        f->failures++;
        fprintf(stderr, "FAIL %s (last message: %s)\n", what, f->log.last);
    }
    return ok;
}

/* The GUID from modelDescription.xml. */
static int read_guid(Fmu *f) {
    char path[4200], buf[8192];
    FILE *fp;
    size_t n;
    const char *g, *e;
    snprintf(path, sizeof path, "%s/modelDescription.xml", f->dir);
    if (!(fp = fopen(path, "rb"))) {
        fprintf(stderr, "cannot open %s\n", path);
        return -1;
    }
    n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = 0;
    if (!(g = strstr(buf, "guid=\"")) || !(e = strchr(g + 6, '"')) || (size_t)(e - g - 6) >= sizeof f->guid) {
        fprintf(stderr, "no guid in %s\n", path);
        return -1;
    }
    memcpy(f->guid, g + 6, (size_t)(e - g - 6));
    f->guid[e - g - 6] = 0;
    return 0;
}

static int open_fmu(Fmu *f, const char *dir, int quiet) {
    char path[4200], err[4400];
    memset(f, 0, sizeof *f);
    f->dir = dir;
    f->log.quiet = quiet;
    if (read_guid(f) != 0) return -1;
    if (file_uri(dir, "resources", f->resources, sizeof f->resources) != 0) {
        fprintf(stderr, "folder path too long: %s\n", dir);
        return -1;
    }
    snprintf(path, sizeof path, "%s/binaries/%s/weirsph.%s", dir, PLATFORM_DIR, LIBRARY_EXT);
    if (!(f->api.lib = lib_open(path, err, sizeof err))) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
#define X(name)                                                                       \
    {                                                                                 \
        void *p = lib_sym(f->api.lib, "fmi2" #name);                                  \
        if (!p) {                                                                     \
            fprintf(stderr, "%s does not export fmi2" #name "\n", path);              \
            return -1;                                                                \
        }                                                                             \
        memcpy(&f->api.name, &p, sizeof p);                                           \
    }
    FMI2_FUNCTIONS(X)
#undef X
    f->callbacks.logger = logger;
    f->callbacks.allocateMemory = calloc;
    f->callbacks.freeMemory = free;
    f->callbacks.stepFinished = NULL;
    f->callbacks.componentEnvironment = &f->log;
    return 0;
}

static fmi2Component instantiate(Fmu *f, const char *name) {
    return f->api.Instantiate(name, fmi2CoSimulation, f->guid, f->resources, &f->callbacks, fmi2False, fmi2True);
}

static int success(fmi2Status s) { return s == fmi2OK || s == fmi2Warning; }

/* ---- exact hex of a double, in C99's %a form (0x1.8p+1), the same on
 * every C library ---- */
static void hex_double(double x, char out[40]) {
    uint64_t b, m;
    int e, k, n = 13;
    char digits[14];
    char *p = out;
    memcpy(&b, &x, sizeof b);
    e = (int)((b >> 52) & 0x7ff);
    m = b & ((UINT64_C(1) << 52) - 1);
    if (b >> 63) *p++ = '-';
    if (e == 0x7ff) {
        strcpy(p, m ? "nan" : "inf");
        return;
    }
    if (e == 0 && m == 0) {
        strcpy(p, "0x0p+0");
        return;
    }
    for (k = 0; k < 13; k++) digits[k] = "0123456789abcdef"[(m >> (48 - 4 * k)) & 15];
    while (n > 0 && digits[n - 1] == '0') n--;
    digits[n] = 0;
    sprintf(p, "0x%d%s%sp%+d", e ? 1 : 0, n ? "." : "", digits, e ? e - 1023 : -1022);
}

/* Prints one line of outputs: the time and every Real output as hex, the
 * particle count. Returns 0 if every getter succeeded. */
static int print_outputs(Fmu *f, fmi2Component c, const char *tag, double t) {
    double v[N_OUT];
    fmi2Integer np = -1;
    fmi2ValueReference vr_np = VR_FLUID_PARTICLES;
    char h[40];
    size_t i;
    int ok = check(f, f->api.GetReal(c, REAL_OUTPUTS, N_OUT, v) == fmi2OK, "fmi2GetReal of the outputs") &&
             check(f, f->api.GetInteger(c, &vr_np, 1, &np) == fmi2OK, "fmi2GetInteger fluid_particles");
    if (!ok) return -1;
    hex_double(t, h);
    printf("%s t=%s", tag, h);
    for (i = 0; i < N_OUT; i++) {
        hex_double(v[i], h);
#ifndef _WIN32
        {
            char ref[64];
            snprintf(ref, sizeof ref, "%a", v[i]);
            check(f, strcmp(ref, h) == 0, "hex_double agrees with printf %a");
        }
#endif
        printf(" %s=%s", REAL_OUTPUT_NAMES[i], h);
    }
    printf(" fluid_particles=%d\n", (int)np);
    return 0;
}

static double get_real(Fmu *f, fmi2Component c, fmi2ValueReference vr) {
    double x = NAN;
    check(f, f->api.GetReal(c, &vr, 1, &x) == fmi2OK, "fmi2GetReal");
    return x;
}

/* Instantiated → Step Mode with the default scene (resources/scene.toml)
 * at `h_over_dx` (0: the scene's), one thread. */
static fmi2Component start(Fmu *f, const char *name, double h_over_dx, int stop_defined, double stop) {
    fmi2Component c = instantiate(f, name);
    fmi2ValueReference vr_threads = VR_THREADS, vr_h = VR_H_OVER_DX;
    fmi2Integer one = 1;
    if (!check(f, c != NULL, "fmi2Instantiate")) return NULL;
    check(f, f->api.SetDebugLogging(c, fmi2True, 0, NULL) == fmi2OK, "fmi2SetDebugLogging");
    check(f, f->api.SetInteger(c, &vr_threads, 1, &one) == fmi2OK, "threads = 1");
    if (h_over_dx > 0) check(f, f->api.SetReal(c, &vr_h, 1, &h_over_dx) == fmi2OK, "h_over_dx");
    check(f, f->api.SetupExperiment(c, fmi2False, 0.0, 0.0, stop_defined, stop) == fmi2OK, "fmi2SetupExperiment");
    check(f, f->api.EnterInitializationMode(c) == fmi2OK, "fmi2EnterInitializationMode");
    if (!check(f, success(f->api.ExitInitializationMode(c)), "fmi2ExitInitializationMode")) {
        f->api.FreeInstance(c);
        return NULL;
    }
    return c;
}

static double last_time(Fmu *f, fmi2Component c) {
    double t = NAN;
    check(f, f->api.GetRealStatus(c, fmi2LastSuccessfulTime, &t) == fmi2OK, "fmi2GetRealStatus");
    return t;
}

/* `steps` steps of h from the FMU's time, each printed with `tag`. */
static int step_and_print(Fmu *f, fmi2Component c, const char *tag, int steps, double h) {
    double t = last_time(f, c);
    int k;
    for (k = 0; k < steps; k++) {
        if (!check(f, success(f->api.DoStep(c, t, h, fmi2True)), "fmi2DoStep")) return -1;
        t += h;
        if (print_outputs(f, c, tag, t) != 0) return -1;
    }
    return 0;
}

/* ---- (a) the life cycle ---- */
static int mode_life(Fmu *f, int steps, double h, double h_over_dx) {
    fmi2Component c;
    check(f, strcmp(f->api.GetVersion(), "2.0") == 0, "fmi2GetVersion is 2.0");
    check(f, strcmp(f->api.GetTypesPlatform(), "default") == 0, "fmi2GetTypesPlatform");
    if (!(c = start(f, "life", h_over_dx, fmi2False, 0.0))) return -1;
    printf("simd: %s\n", f->log.simd[0] ? f->log.simd : "unknown");
    print_outputs(f, c, "out", 0.0);
    step_and_print(f, c, "out", steps, h);
    {
        double head = get_real(f, c, 100), q = get_real(f, c, 101);
        fprintf(stderr, "life: t = %.6f s, weir head %.5f m, weir discharge %.5f m2/s\n", last_time(f, c), head, q);
    }
    check(f, f->api.Terminate(c) == fmi2OK, "fmi2Terminate");
    f->api.FreeInstance(c);
    return 0;
}

/* ---- (b) FMU states ---- */
typedef struct {
    char *bytes;
    size_t n;
} Bytes;

static Bytes serialize(Fmu *f, fmi2Component c, fmi2FMUstate s) {
    Bytes b = {NULL, 0};
    if (!check(f, f->api.SerializedFMUstateSize(c, s, &b.n) == fmi2OK && b.n > 0, "fmi2SerializedFMUstateSize"))
        return b;
    b.bytes = (char *)malloc(b.n);
    if (!check(f, b.bytes && f->api.SerializeFMUstate(c, s, b.bytes, b.n) == fmi2OK, "fmi2SerializeFMUstate")) {
        free(b.bytes);
        b.bytes = NULL;
    }
    return b;
}

/* Outputs of `steps` steps as one string (for comparing two runs). */
static char *run_capture(Fmu *f, fmi2Component c, int steps, double h) {
    size_t cap = (size_t)steps * 64 * N_OUT + 64, len = 0;
    char *out = (char *)calloc(1, cap);
    double t = last_time(f, c), v[N_OUT];
    int k;
    size_t i;
    for (k = 0; k < steps && out; k++) {
        if (!check(f, success(f->api.DoStep(c, t, h, fmi2False)), "fmi2DoStep (capture)")) break;
        t += h;
        if (!check(f, f->api.GetReal(c, REAL_OUTPUTS, N_OUT, v) == fmi2OK, "fmi2GetReal (capture)")) break;
        for (i = 0; i < N_OUT; i++) {
            hex_double(v[i], out + len);
            len += strlen(out + len);
            out[len++] = ' ';
        }
        out[len++] = '\n';
    }
    return out;
}

static int mode_state(Fmu *f, int n1, int n2, double h, double h_over_dx, const char *save) {
    fmi2Component a, b;
    fmi2FMUstate sa = NULL, sb = NULL;
    Bytes bytes;
    char *ra, *rb, *rc;
    double t1;
    if (!(a = start(f, "state_a", h_over_dx, fmi2False, 0.0))) return -1;
    printf("simd: %s\n", f->log.simd[0] ? f->log.simd : "unknown");
    step_and_print(f, a, "before", n1, h);
    t1 = last_time(f, a);
    check(f, f->api.GetFMUstate(a, &sa) == fmi2OK && sa != NULL, "fmi2GetFMUstate");
    bytes = serialize(f, a, sa);
    if (!bytes.bytes) return -1;
    if (save) {
        FILE *fp = fopen(save, "wb");
        if (!check(f, fp && fwrite(bytes.bytes, 1, bytes.n, fp) == bytes.n && fclose(fp) == 0, "writing the state file"))
            return -1;
    }
    {
        char h1[40];
        hex_double(t1, h1);
        printf("state: t=%s bytes=%lu\n", h1, (unsigned long)bytes.n);
    }
    ra = run_capture(f, a, n2, h);
    /* into a fresh instance */
    b = instantiate(f, "state_b");
    check(f, b != NULL, "fmi2Instantiate (b)");
    check(f, f->api.DeSerializeFMUstate(b, bytes.bytes, bytes.n, &sb) == fmi2OK && sb, "fmi2DeSerializeFMUstate");
    check(f, f->api.SetFMUstate(b, sb) == fmi2OK, "fmi2SetFMUstate (fresh instance)");
    check(f, last_time(f, b) == t1, "restored time");
    rb = run_capture(f, b, n2, h);
    /* back into the first one */
    check(f, f->api.SetFMUstate(a, sa) == fmi2OK, "fmi2SetFMUstate (same instance)");
    check(f, last_time(f, a) == t1, "restored time (same instance)");
    step_and_print(f, a, "after", n2, h);
    check(f, f->api.SetFMUstate(a, sa) == fmi2OK, "fmi2SetFMUstate (again)");
    rc = run_capture(f, a, n2, h);
    check(f, ra && rb && strcmp(ra, rb) == 0, "a deserialized state continues bit-identically in a fresh instance");
    check(f, ra && rc && strcmp(ra, rc) == 0, "fmi2SetFMUstate continues bit-identically in the same instance");
    check(f, f->api.FreeFMUstate(a, &sa) == fmi2OK && sa == NULL, "fmi2FreeFMUstate");
    f->api.FreeInstance(a);
    f->api.FreeInstance(b); /* frees sb with it */
    free(ra);
    free(rb);
    free(rc);
    free(bytes.bytes);
    fprintf(stderr, "state: %d + %d steps of %g s, state of %lu bytes: %s\n", n1, n2, h, (unsigned long)bytes.n,
            f->failures ? "FAILED" : "bit-identical");
    return 0;
}

static int mode_restore(Fmu *f, const char *file, int n2, double h) {
    Bytes b = {NULL, 0};
    FILE *fp = fopen(file, "rb");
    fmi2Component c;
    fmi2FMUstate s = NULL;
    long len;
    if (!check(f, fp != NULL, "opening the state file")) return -1;
    fseek(fp, 0, SEEK_END);
    len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    b.n = len > 0 ? (size_t)len : 0;
    b.bytes = (char *)malloc(b.n + 1);
    if (!check(f, b.bytes && fread(b.bytes, 1, b.n, fp) == b.n, "reading the state file")) return -1;
    fclose(fp);
    c = instantiate(f, "restore");
    if (!check(f, c != NULL, "fmi2Instantiate")) return -1;
    if (!check(f, f->api.DeSerializeFMUstate(c, b.bytes, b.n, &s) == fmi2OK, "fmi2DeSerializeFMUstate of the file"))
        return -1;
    check(f, f->api.SetFMUstate(c, s) == fmi2OK, "fmi2SetFMUstate");
    {
        char h1[40];
        hex_double(last_time(f, c), h1);
        printf("state: t=%s bytes=%lu\n", h1, (unsigned long)b.n);
    }
    step_and_print(f, c, "after", n2, h);
    check(f, f->api.Terminate(c) == fmi2OK, "fmi2Terminate");
    f->api.FreeInstance(c);
    free(b.bytes);
    return 0;
}

/* ---- (c) refused calls ---- */
#define EXPECT(call, status, what) check(f, (call) == (status), what)
#define REFUSED(call, what) EXPECT(call, fmi2Error, what)

static fmi2Status set_scene(Fmu *f, fmi2Component c, const char *scene) {
    fmi2ValueReference vr = VR_SCENE;
    return f->api.SetString(c, &vr, 1, &scene);
}

static int mode_bad(Fmu *f) {
    fmi2Component c, d;
    fmi2ValueReference vr_h = VR_H_OVER_DX, vr_q = VR_Q_IN, vr_out = 100, vr_bad = 9999, vr_int = VR_FLUID_PARTICLES;
    double x = 0, hd = 10.0, nan_value = NAN, t = 0;
    fmi2Integer iv = 0;
    fmi2FMUstate s = NULL, s2 = NULL, good = NULL, foreign = (fmi2FMUstate)&x;
    fmi2Status st;
    Bytes b;
    size_t i, k;
    int size_ok;

    /* no instance */
    REFUSED(f->api.DoStep(NULL, 0, 0.01, fmi2False), "fmi2DoStep(NULL)");
    REFUSED(f->api.GetReal(NULL, &vr_out, 1, &x), "fmi2GetReal(NULL)");
    REFUSED(f->api.Reset(NULL), "fmi2Reset(NULL)");
    f->api.FreeInstance(NULL);
    check(f, f->api.Instantiate("bad", fmi2CoSimulation, "{not-the-guid}", f->resources, &f->callbacks, 0, 0) == NULL,
          "a wrong GUID is refused");
    check(f, f->api.Instantiate("bad", fmi2ModelExchange, f->guid, f->resources, &f->callbacks, 0, 0) == NULL,
          "Model Exchange is refused");
    check(f, f->api.Instantiate(NULL, fmi2CoSimulation, f->guid, f->resources, &f->callbacks, 0, 0) == NULL,
          "a NULL instance name is refused");

    /* Instantiated */
    c = instantiate(f, "bad");
    if (!check(f, c != NULL, "fmi2Instantiate")) return -1;
    REFUSED(f->api.DoStep(c, 0, 0.01, fmi2False), "fmi2DoStep in Instantiated");
    REFUSED(f->api.Terminate(c), "fmi2Terminate in Instantiated");
    REFUSED(f->api.ExitInitializationMode(c), "fmi2ExitInitializationMode in Instantiated");
    REFUSED(f->api.GetReal(c, &vr_out, 1, &x), "fmi2GetReal in Instantiated");
    REFUSED(f->api.GetRealStatus(c, fmi2LastSuccessfulTime, &t), "fmi2GetRealStatus in Instantiated");
    REFUSED(f->api.SetReal(c, &vr_h, 1, &nan_value), "h_over_dx = NaN");
    REFUSED(f->api.SetReal(c, &vr_bad, 1, &x), "an unknown value reference");
    REFUSED(f->api.SetReal(c, &vr_int, 1, &x), "fmi2SetReal of an Integer output");
    REFUSED(f->api.SetReal(c, NULL, 1, &x), "fmi2SetReal with a NULL array");
    EXPECT(f->api.SetReal(c, NULL, 0, NULL), fmi2OK, "fmi2SetReal of nothing");
    REFUSED(f->api.SetupExperiment(c, fmi2False, 0, 1.0, fmi2True, 0.5), "stop time before start time");
    EXPECT(set_scene(f, c, "tank"), fmi2OK, "scene = tank");
    EXPECT(f->api.SetReal(c, &vr_h, 1, &hd), fmi2OK, "h_over_dx = 10");
    EXPECT(f->api.SetupExperiment(c, fmi2False, 0, 0, fmi2True, 0.01), fmi2OK, "fmi2SetupExperiment, stop 0.01");
    EXPECT(f->api.EnterInitializationMode(c), fmi2OK, "fmi2EnterInitializationMode");
    /* Initialization Mode */
    REFUSED(f->api.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), "fmi2SetupExperiment in Initialization Mode");
    REFUSED(f->api.EnterInitializationMode(c), "fmi2EnterInitializationMode twice");
    REFUSED(f->api.DoStep(c, 0, 0.01, fmi2False), "fmi2DoStep in Initialization Mode");
    REFUSED(f->api.Terminate(c), "fmi2Terminate in Initialization Mode");
    check(f, success(f->api.ExitInitializationMode(c)), "fmi2ExitInitializationMode");
    /* Step Mode */
    REFUSED(f->api.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), "fmi2SetupExperiment in Step Mode");
    REFUSED(f->api.EnterInitializationMode(c), "fmi2EnterInitializationMode in Step Mode");
    REFUSED(f->api.ExitInitializationMode(c), "fmi2ExitInitializationMode in Step Mode");
    REFUSED(f->api.SetReal(c, &vr_h, 1, &hd), "a fixed parameter after initialization");
    REFUSED(f->api.SetReal(c, &vr_q, 1, &nan_value), "q_in = NaN");
    REFUSED(f->api.GetReal(c, &vr_int, 1, &x), "fmi2GetReal of an Integer");
    REFUSED(f->api.GetInteger(c, &vr_out, 1, &iv), "fmi2GetInteger of a Real");
    REFUSED(f->api.GetReal(c, &vr_out, 1, NULL), "fmi2GetReal into NULL");
    REFUSED(f->api.DoStep(c, 0.5, 0.005, fmi2False), "a step not from the FMU's time");
    REFUSED(f->api.DoStep(c, 0, -0.005, fmi2False), "a negative step");
    REFUSED(f->api.DoStep(c, 0, 0, fmi2False), "a zero step");
    REFUSED(f->api.DoStep(c, 0, nan_value, fmi2False), "a NaN step");
    REFUSED(f->api.DoStep(c, 0, 0.02, fmi2False), "a step past the stop time");
    check(f, last_time(f, c) == 0.0, "a refused step changes nothing");
    check(f, success(f->api.DoStep(c, 0, 0.005, fmi2False)), "fmi2DoStep after refused calls");
    check(f, success(f->api.DoStep(c, 0.005, 0.005, fmi2False)), "fmi2DoStep up to the stop time");
    REFUSED(f->api.DoStep(c, 0.01, 0.001, fmi2False), "a step past the stop time (at it)");
    check(f, last_time(f, c) == 0.01, "the time is the stop time");
    REFUSED(f->api.CancelStep(c), "fmi2CancelStep");
    REFUSED(f->api.GetDirectionalDerivative(c, &vr_out, 1, &vr_q, 1, &x, &x), "fmi2GetDirectionalDerivative");
    REFUSED(f->api.SetRealInputDerivatives(c, &vr_q, 1, &iv, &x), "fmi2SetRealInputDerivatives");
    REFUSED(f->api.GetRealOutputDerivatives(c, &vr_out, 1, &iv, &x), "fmi2GetRealOutputDerivatives");
    EXPECT(f->api.GetStatus(c, fmi2DoStepStatus, (fmi2Status *)&st), fmi2Discard, "fmi2GetStatus");

    /* FMU states: corrupted, truncated, padded, foreign */
    EXPECT(f->api.GetFMUstate(c, &s), fmi2OK, "fmi2GetFMUstate");
    b = serialize(f, c, s);
    if (!b.bytes) return -1;
    size_ok = f->api.SerializeFMUstate(c, s, b.bytes, b.n - 1) == fmi2Error;
    check(f, size_ok, "fmi2SerializeFMUstate into a buffer one byte short");
    REFUSED(f->api.SetFMUstate(c, foreign), "fmi2SetFMUstate of a foreign pointer");
    REFUSED(f->api.SerializedFMUstateSize(c, foreign, &k), "fmi2SerializedFMUstateSize of a foreign pointer");
    REFUSED(f->api.DeSerializeFMUstate(c, NULL, b.n, &s2), "fmi2DeSerializeFMUstate of NULL");
    {
        size_t flips[] = {0, 9, 13, 20, 30, b.n / 3, b.n / 2, b.n - 9, b.n - 1};
        size_t cuts[] = {0, 8, 31, b.n / 2, b.n - 8, b.n - 1};
        char *bad = (char *)malloc(b.n + 1);
        char what[96];
        for (i = 0; i < sizeof flips / sizeof flips[0]; i++) {
            memcpy(bad, b.bytes, b.n);
            bad[flips[i]] ^= 1;
            s2 = NULL;
            snprintf(what, sizeof what, "a state with byte %lu of %lu flipped is refused", (unsigned long)flips[i],
                     (unsigned long)b.n);
            check(f, f->api.DeSerializeFMUstate(c, bad, b.n, &s2) == fmi2Error && s2 == NULL, what);
        }
        for (i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
            snprintf(what, sizeof what, "a state truncated to %lu of %lu bytes is refused", (unsigned long)cuts[i],
                     (unsigned long)b.n);
            REFUSED(f->api.DeSerializeFMUstate(c, b.bytes, cuts[i], &s2), what);
        }
        memcpy(bad, b.bytes, b.n);
        bad[b.n] = 0;
        REFUSED(f->api.DeSerializeFMUstate(c, bad, b.n + 1, &s2), "a padded state is refused");
        free(bad);
    }
    EXPECT(f->api.DeSerializeFMUstate(c, b.bytes, b.n, &s2), fmi2OK, "the intact state deserializes");
    d = instantiate(f, "other");
    if (check(f, d != NULL, "fmi2Instantiate (second)")) {
        REFUSED(f->api.SetFMUstate(d, s), "fmi2SetFMUstate of another instance's state");
        f->api.FreeInstance(d);
    }

    /* Terminated */
    EXPECT(f->api.Terminate(c), fmi2OK, "fmi2Terminate");
    REFUSED(f->api.DoStep(c, 0.01, 0.001, fmi2False), "fmi2DoStep after fmi2Terminate");
    REFUSED(f->api.Terminate(c), "fmi2Terminate twice");
    REFUSED(f->api.SetReal(c, &vr_q, 1, &x), "fmi2SetReal after fmi2Terminate");
    EXPECT(f->api.GetReal(c, &vr_out, 1, &x), fmi2OK, "fmi2GetReal after fmi2Terminate");
    EXPECT(f->api.SetFMUstate(c, s2), fmi2OK, "fmi2SetFMUstate after fmi2Terminate (restores Step Mode)");
    EXPECT(f->api.Terminate(c), fmi2OK, "fmi2Terminate of the restored state");
    EXPECT(f->api.Reset(c), fmi2OK, "fmi2Reset");
    REFUSED(f->api.GetReal(c, &vr_out, 1, &x), "fmi2GetReal after fmi2Reset");

    /* The error phase: a solver failure */
    EXPECT(set_scene(f, c, BLOW_UP_SCENE), fmi2OK, "the blow-up scene");
    EXPECT(f->api.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), fmi2OK, "fmi2SetupExperiment");
    EXPECT(f->api.EnterInitializationMode(c), fmi2OK, "fmi2EnterInitializationMode");
    check(f, success(f->api.ExitInitializationMode(c)), "fmi2ExitInitializationMode (blow-up scene)");
    EXPECT(f->api.GetFMUstate(c, &good), fmi2OK, "fmi2GetFMUstate before the failure");
    REFUSED(f->api.DoStep(c, 0, 0.5, fmi2False), "the blow-up step fails");
    REFUSED(f->api.DoStep(c, 0, 1e-5, fmi2False), "after fmi2Error: fmi2DoStep");
    REFUSED(f->api.Terminate(c), "after fmi2Error: fmi2Terminate");
    REFUSED(f->api.SetReal(c, &vr_q, 1, &x), "after fmi2Error: fmi2SetReal");
    REFUSED(f->api.EnterInitializationMode(c), "after fmi2Error: fmi2EnterInitializationMode");
    REFUSED(f->api.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), "after fmi2Error: fmi2SetupExperiment");
    REFUSED(f->api.GetRealStatus(c, fmi2LastSuccessfulTime, &t), "after fmi2Error: fmi2GetRealStatus");
    EXPECT(f->api.GetReal(c, &vr_out, 1, &x), fmi2OK, "after fmi2Error: the last good outputs are readable");
    EXPECT(f->api.SetFMUstate(c, good), fmi2OK, "after fmi2Error: fmi2SetFMUstate");
    check(f, success(f->api.DoStep(c, 0, 1e-5, fmi2False)), "a restored state steps again");
    REFUSED(f->api.DoStep(c, 1e-5, 0.5, fmi2False), "the blow-up step fails again");
    EXPECT(f->api.Reset(c), fmi2OK, "after fmi2Error: fmi2Reset");
    REFUSED(f->api.DoStep(c, 0, 1e-5, fmi2False), "fmi2DoStep after fmi2Reset");
    EXPECT(f->api.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), fmi2OK, "fmi2SetupExperiment after fmi2Reset");
    f->api.FreeInstance(c); /* frees s, s2, good */
    free(b.bytes);
    fprintf(stderr, "bad: %ld failures, %ld errors logged\n", f->failures, f->log.errors);
    return 0;
}

/* ---- (d) random call sequences against the state table ---- */

/* Phases of the FMI 2.0 Co-Simulation state machine (section 4.2.4). */
enum { PH_I = 1, PH_N = 2, PH_C = 4, PH_F = 8, PH_T = 16, PH_E = 32, PH_ALL = 63 };

/* The client's own copy of the standard's table: the phases in which
 * each function may be called (the Reference FMUs' masks). */
enum Op {
    OP_SETUP, OP_ENTER, OP_EXIT, OP_STEP, OP_STEP_BAD_T, OP_STEP_BAD_H, OP_STEP_PAST_STOP, OP_BLOWUP_STEP,
    OP_TERMINATE, OP_RESET, OP_GET_OUT, OP_GET_BAD_VR, OP_SET_Q, OP_SET_Q_NAN, OP_SET_FIXED, OP_GET_STATE,
    OP_SET_STATE, OP_SET_FOREIGN_STATE, OP_FREE_STATE, OP_SERIALIZE_ROUNDTRIP, OP_DESERIALIZE_CORRUPT,
    OP_STATUS, OP_DEBUG_LOGGING, OP_UNSUPPORTED, OP_CANCEL, N_OPS
};
static const char *const OP_NAMES[N_OPS] = {
    "SetupExperiment", "EnterInitializationMode", "ExitInitializationMode", "DoStep", "DoStep(bad t)",
    "DoStep(bad h)", "DoStep(past stop)", "DoStep(blow-up)", "Terminate", "Reset", "GetReal", "GetReal(bad vr)",
    "SetReal(q_in)", "SetReal(q_in=NaN)", "SetReal(h_over_dx)", "GetFMUstate", "SetFMUstate",
    "SetFMUstate(foreign)", "FreeFMUstate", "Serialize+DeSerialize", "DeSerialize(corrupt)", "GetRealStatus",
    "SetDebugLogging", "GetDirectionalDerivative", "CancelStep"};

static int allowed(enum Op op) {
    switch (op) {
    case OP_SETUP:
    case OP_ENTER: return PH_I;
    case OP_EXIT: return PH_N;
    case OP_STEP:
    case OP_STEP_BAD_T:
    case OP_STEP_BAD_H:
    case OP_STEP_PAST_STOP:
    case OP_BLOWUP_STEP: return PH_C;
    case OP_TERMINATE: return PH_C | PH_F;
    case OP_GET_OUT:
    case OP_GET_BAD_VR: return PH_N | PH_C | PH_F | PH_T | PH_E;
    case OP_SET_Q:
    case OP_SET_Q_NAN:
    case OP_SET_FIXED: return PH_I | PH_N | PH_C;
    case OP_STATUS: return PH_C | PH_F | PH_T;
    case OP_UNSUPPORTED: return PH_N | PH_C | PH_F | PH_T | PH_E;
    case OP_CANCEL: return 0;
    default: return PH_ALL; /* reset, debug logging, the FMU-state functions */
    }
}

/* What the client knows of the instance. */
typedef struct {
    int phase;
    double time;
    int blowup; /* the scene is the blow-up scene */
    int built;  /* a simulation was built (since the last reset) */
} Model;

#define MAX_STATES 8
typedef struct {
    fmi2FMUstate handle;
    Model model;
} Saved;

typedef struct {
    uint64_t rng;
    Fmu *f;
    fmi2Component c;
    Model m;
    int stop_defined;
    double stop;
    Saved saved[MAX_STATES];
    int n_saved;
    long calls, refusals; /* calls made, of them expected to return fmi2Error */
    int phases;           /* the phases the instance was in */
    char trace[64 * 48];
} Seq;

static uint32_t next_random(uint64_t *s) {
    /* splitmix64 */
    uint64_t z = (*s += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return (uint32_t)((z ^ (z >> 31)) >> 32);
}

static int expect(Seq *q, enum Op op, fmi2Status got, int want_success) {
    char what[3400];
    int ok = want_success ? success(got) : got == fmi2Error;
    size_t len = strlen(q->trace);
    q->calls++;
    q->refusals += !want_success;
    q->phases |= q->m.phase;
    if (len + 40 < sizeof q->trace) snprintf(q->trace + len, sizeof q->trace - len, " %s=%d", OP_NAMES[op], (int)got);
    if (!ok) {
        snprintf(what, sizeof what, "%s in phase mask %d returned %d, the table says %s; calls:%s", OP_NAMES[op],
                 q->m.phase, (int)got, want_success ? "OK/Warning" : "fmi2Error", q->trace);
        check(q->f, 0, what);
    }
    return ok;
}

/* A fresh instance's set-up: the cheap tank (or the blow-up scene) at H/dx
 * 10, one thread; valid calls in Instantiated. */
static int prologue(Seq *q) {
    fmi2ValueReference vr_h = VR_H_OVER_DX, vr_threads = VR_THREADS;
    double hd = 10.0;
    fmi2Integer one = 1;
    Fmu *f = q->f;
    q->m.blowup = next_random(&q->rng) % 10 == 0;
    q->m.built = 0;
    return check(f, set_scene(f, q->c, q->m.blowup ? BLOW_UP_SCENE : "tank") == fmi2OK, "random: scene") &&
           check(f, f->api.SetReal(q->c, &vr_h, 1, &hd) == fmi2OK, "random: h_over_dx") &&
           check(f, f->api.SetInteger(q->c, &vr_threads, 1, &one) == fmi2OK, "random: threads");
}

static void random_call(Seq *q) {
    Fmu *f = q->f;
    const Api *a = &f->api;
    fmi2Component c = q->c;
    enum Op op = (enum Op)(next_random(&q->rng) % N_OPS);
    int ok, tries;
    /* Half the calls are drawn among those the table allows now, so that
     * sequences get deep into the life cycle; the others at random. */
    for (tries = 0; next_random(&q->rng) % 2 && tries < 16 && !(allowed(op) & q->m.phase); tries++)
        op = (enum Op)(next_random(&q->rng) % N_OPS);
    ok = (allowed(op) & q->m.phase) != 0;
    fmi2ValueReference vr_q = VR_Q_IN, vr_h = VR_H_OVER_DX, vr_bad = 777, vr_out = 100;
    double x = 0.1 * (next_random(&q->rng) % 3), nan_value = NAN, hd = 10.0, h = 0.001 * (1 + next_random(&q->rng) % 4);
    fmi2Status s;
    /* The blow-up scene steps only to fail, the tank does not step into
     * a failure: keep each scene to its kind of step. */
    if (op == OP_STEP && q->m.blowup) op = OP_BLOWUP_STEP;
    if (op == OP_BLOWUP_STEP && !q->m.blowup) op = OP_STEP;
    switch (op) {
    case OP_SETUP: {
        int defined = next_random(&q->rng) % 2;
        double stop = 0.004 * (1 + next_random(&q->rng) % 4);
        s = a->SetupExperiment(c, fmi2False, 0, 0.0, defined, stop);
        if (expect(q, op, s, ok) && ok) {
            q->stop_defined = defined;
            q->stop = stop;
        }
        break;
    }
    case OP_ENTER:
        if (expect(q, op, a->EnterInitializationMode(c), ok) && ok) q->m.phase = PH_N;
        break;
    case OP_EXIT:
        if (expect(q, op, a->ExitInitializationMode(c), ok) && ok) {
            q->m.phase = PH_C;
            q->m.built = 1;
        }
        break;
    case OP_STEP:
        if (q->stop_defined && q->m.time + h > q->stop + 1e-6 * (q->stop > 1 ? q->stop : 1)) op = OP_STEP_PAST_STOP;
        else {
            if (expect(q, op, a->DoStep(c, q->m.time, h, fmi2False), ok) && ok) q->m.time += h;
            break;
        }
        /* fall through */
    case OP_STEP_PAST_STOP:
        h = q->stop_defined ? q->stop - q->m.time + 0.01 : 0.01;
        if (!q->stop_defined && q->m.blowup) {
            expect(q, OP_STEP_BAD_T, a->DoStep(c, q->m.time + 1.0, h, fmi2False), 0);
            break;
        }
        if (!q->stop_defined) op = OP_STEP;
        s = a->DoStep(c, q->m.time, h, fmi2False);
        if (q->stop_defined) expect(q, op, s, 0);
        else if (expect(q, op, s, ok) && ok) q->m.time += h;
        break;
    case OP_BLOWUP_STEP:
        /* From t = 0 by 0.5 s the solver fails (the error phase); past a
         * stop time, or from later, the step is refused or may pass: only
         * the t = 0 case is predictable. */
        if (q->m.time != 0.0 || q->stop_defined) {
            expect(q, OP_STEP_BAD_T, a->DoStep(c, q->m.time + 1.0, 0.5, fmi2False), 0);
            break;
        }
        expect(q, op, a->DoStep(c, 0.0, 0.5, fmi2False), 0);
        if (ok) q->m.phase = PH_E;
        break;
    case OP_STEP_BAD_T:
        expect(q, op, a->DoStep(c, q->m.time + 0.5, h, fmi2False), 0);
        break;
    case OP_STEP_BAD_H:
        expect(q, op, a->DoStep(c, q->m.time, next_random(&q->rng) % 2 ? -h : nan_value, fmi2False), 0);
        break;
    case OP_TERMINATE:
        if (expect(q, op, a->Terminate(c), ok) && ok) q->m.phase = PH_T;
        break;
    case OP_RESET:
        if (expect(q, op, a->Reset(c), ok)) {
            q->m.phase = PH_I;
            q->m.time = 0;
            q->stop_defined = 0;
            prologue(q);
        }
        break;
    case OP_GET_OUT: {
        double v[N_OUT];
        s = a->GetReal(c, REAL_OUTPUTS, N_OUT, v);
        if (expect(q, op, s, ok) && ok && q->m.phase == PH_N) q->m.built = 1;
        break;
    }
    case OP_GET_BAD_VR:
        expect(q, op, a->GetReal(c, &vr_bad, 1, &x), 0);
        break;
    case OP_SET_Q:
        expect(q, op, a->SetReal(c, &vr_q, 1, &x), ok);
        break;
    case OP_SET_Q_NAN:
        expect(q, op, a->SetReal(c, &vr_q, 1, &nan_value), 0);
        break;
    case OP_SET_FIXED:
        /* a fixed parameter: only before initialization */
        expect(q, op, a->SetReal(c, &vr_h, 1, &hd), ok && (q->m.phase & (PH_I | PH_N)));
        break;
    case OP_GET_STATE:
        if (q->n_saved < MAX_STATES) {
            fmi2FMUstate st = NULL;
            if (expect(q, op, a->GetFMUstate(c, &st), 1)) {
                q->saved[q->n_saved].handle = st;
                q->saved[q->n_saved].model = q->m;
                q->n_saved++;
            }
        } else {
            /* overwrite an existing one */
            int i = (int)(next_random(&q->rng) % MAX_STATES);
            if (expect(q, op, a->GetFMUstate(c, &q->saved[i].handle), 1)) q->saved[i].model = q->m;
        }
        break;
    case OP_SET_STATE:
        if (q->n_saved > 0) {
            int i = (int)(next_random(&q->rng) % (unsigned)q->n_saved);
            s = a->SetFMUstate(c, q->saved[i].handle);
            /* A state taken after a solver failure may not restore (a
             * broken simulation): then nothing changes. */
            if (q->saved[i].model.phase == PH_E && s == fmi2Error) break;
            if (expect(q, op, s, 1)) q->m = q->saved[i].model;
        }
        break;
    case OP_SET_FOREIGN_STATE:
        expect(q, op, a->SetFMUstate(c, (fmi2FMUstate)&x), 0);
        break;
    case OP_FREE_STATE:
        if (q->n_saved > 0) {
            int i = (int)(next_random(&q->rng) % (unsigned)q->n_saved);
            if (expect(q, op, a->FreeFMUstate(c, &q->saved[i].handle), 1))
                check(f, q->saved[i].handle == NULL, "fmi2FreeFMUstate sets the handle to NULL");
            q->saved[i] = q->saved[--q->n_saved];
        }
        break;
    case OP_SERIALIZE_ROUNDTRIP:
    case OP_DESERIALIZE_CORRUPT:
        if (q->n_saved > 0 && q->n_saved < MAX_STATES) {
            int i = (int)(next_random(&q->rng) % (unsigned)q->n_saved);
            size_t n = 0;
            char *buf;
            fmi2FMUstate st = NULL;
            if (!expect(q, op, a->SerializedFMUstateSize(c, q->saved[i].handle, &n), 1)) break;
            buf = (char *)malloc(n ? n : 1);
            if (buf && expect(q, op, a->SerializeFMUstate(c, q->saved[i].handle, buf, n), 1)) {
                int corrupt = op == OP_DESERIALIZE_CORRUPT;
                if (corrupt) buf[next_random(&q->rng) % n] ^= (char)(1 << (next_random(&q->rng) % 8));
                s = a->DeSerializeFMUstate(c, buf, n, &st);
                if (!corrupt && q->saved[i].model.phase == PH_E && s == fmi2Error) {
                    free(buf);
                    break;
                }
                if (expect(q, op, s, !corrupt) && !corrupt) {
                    q->saved[q->n_saved].handle = st;
                    q->saved[q->n_saved].model = q->saved[i].model;
                    q->n_saved++;
                }
            }
            free(buf);
        }
        break;
    case OP_STATUS: {
        double t = -1;
        s = a->GetRealStatus(c, fmi2LastSuccessfulTime, &t);
        if (expect(q, op, s, ok) && ok) check(f, t == q->m.time, "fmi2LastSuccessfulTime is the FMU's time");
        break;
    }
    case OP_DEBUG_LOGGING:
        expect(q, op, a->SetDebugLogging(c, next_random(&q->rng) % 2, 0, NULL), 1);
        break;
    case OP_UNSUPPORTED:
        expect(q, op, a->GetDirectionalDerivative(c, &vr_out, 1, &vr_q, 1, &x, &x), 0);
        break;
    case OP_CANCEL:
        expect(q, op, a->CancelStep(c), 0);
        break;
    default: break;
    }
}

typedef struct {
    const char *dir;
    uint64_t seed;
    long first, count;
} Batch;

static int random_batch(void *arg) {
    Batch *b = (Batch *)arg;
    Fmu fmu;
    long k, calls = 0, refusals = 0;
    int phases = 0;
    if (open_fmu(&fmu, b->dir, 1) != 0) return 1;
    for (k = b->first; k < b->first + b->count; k++) {
        Seq q;
        int len, i;
        memset(&q, 0, sizeof q);
        q.rng = b->seed * UINT64_C(1000003) + (uint64_t)k;
        q.f = &fmu;
        q.c = instantiate(&fmu, "random");
        if (!check(&fmu, q.c != NULL, "random: fmi2Instantiate")) break;
        q.m.phase = PH_I;
        prologue(&q);
        len = 4 + (int)(next_random(&q.rng) % 36);
        for (i = 0; i < len && fmu.failures == 0; i++) random_call(&q);
        calls += q.calls;
        refusals += q.refusals;
        phases |= q.phases | q.m.phase;
        fmu.api.FreeInstance(q.c); /* frees its states */
        if (fmu.failures) {
            fprintf(stderr, "FAIL random sequence %ld (seed %llu)\n", k, (unsigned long long)b->seed);
            break;
        }
    }
    fprintf(stderr, "random batch %ld..%ld: %ld calls checked, %ld of them refusals; phases reached:%s%s%s%s%s\n",
            b->first, b->first + b->count - 1, calls, refusals, phases & PH_I ? " Instantiated" : "",
            phases & PH_N ? " Initialization" : "", phases & PH_C ? " StepComplete" : "",
            phases & PH_T ? " Terminated" : "", phases & PH_E ? " Error" : "");
    return fmu.failures ? 1 : 0;
}

static int mode_random(Fmu *f, uint64_t seed, long sequences, long batch) {
    long first, failed = 0;
    for (first = 0; first < sequences; first += batch) {
        Batch b;
        char what[64];
        b.dir = f->dir;
        b.seed = seed;
        b.first = first;
        b.count = first + batch > sequences ? sequences - first : batch;
        snprintf(what, sizeof what, "random batch %ld..%ld", first, first + b.count - 1);
        if (run_isolated(random_batch, &b, 120, what) != 0) {
            failed++;
            fprintf(stderr, "FAIL %s\n", what);
        }
    }
    fprintf(stderr, "random: %ld sequences (seed %llu) in batches of %ld: %ld batches failed\n", sequences,
            (unsigned long long)seed, batch, failed);
    f->failures += failed;
    return 0;
}

static int usage(void) {
    fprintf(stderr,
            "usage: fmi2_client DIR life STEPS H [H_OVER_DX]\n"
            "       fmi2_client DIR state N1 N2 H [H_OVER_DX] [SAVE_FILE]\n"
            "       fmi2_client DIR restore FILE N2 H\n"
            "       fmi2_client DIR bad\n"
            "       fmi2_client DIR random SEED SEQUENCES [BATCH]\n");
    return 2;
}

int main(int argc, char **argv) {
    Fmu f;
    const char *mode;
    stdout_binary();
    if (argc < 3) return usage();
    mode = argv[2];
    if (strcmp(mode, "random") == 0) {
        /* the children load the library themselves */
        memset(&f, 0, sizeof f);
        f.dir = argv[1];
        if (argc < 5) return usage();
        mode_random(&f, strtoull(argv[3], NULL, 10), atol(argv[4]), argc > 5 ? atol(argv[5]) : 100);
    } else {
        if (open_fmu(&f, argv[1], getenv("FMI2_CLIENT_VERBOSE") == NULL) != 0) return 1;
        if (strcmp(mode, "life") == 0 && argc >= 5)
            mode_life(&f, atoi(argv[3]), atof(argv[4]), argc > 5 ? atof(argv[5]) : 0);
        else if (strcmp(mode, "state") == 0 && argc >= 6)
            mode_state(&f, atoi(argv[3]), atoi(argv[4]), atof(argv[5]), argc > 6 ? atof(argv[6]) : 0,
                       argc > 7 ? argv[7] : NULL);
        else if (strcmp(mode, "restore") == 0 && argc >= 6)
            mode_restore(&f, argv[3], atoi(argv[4]), atof(argv[5]));
        else if (strcmp(mode, "bad") == 0)
            mode_bad(&f);
        else
            return usage();
        /* the library stays loaded: the FMU pins itself (worker threads) */
    }
    if (f.failures) fprintf(stderr, "fmi2_client %s: %ld checks FAILED\n", mode, f.failures);
    fflush(stdout);
    return f.failures ? 1 : 0;
}
