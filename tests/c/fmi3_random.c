/* Seeded random call sequences for weirsph-fmi3.fmu (FMI 3.0
 * Co-Simulation), every return code checked against this client's own
 * copy of the FMI 3.0 state machine (not the FMU's `Call::allowed`):
 *
 *   fmi3_random UNPACKED_FMU_DIR SEED SEQUENCES [BATCH]
 *
 * Each sequence instantiates the FMU (the cheap "tank" scene at H/dx 10,
 * one thread; one in ten the blow-up scene, whose first step fails: the
 * error phase), makes 4..39 random calls (half of them drawn among those
 * the table allows in the current state, so that sequences get deep into
 * the life cycle) and frees the instance. Every batch of BATCH sequences
 * runs in a forked child with a time limit (tests/c/platform.h): a crash
 * or a hang fails that batch, not the run. Any mismatch prints the seed,
 * the sequence number and its call trace; the exit code is then 1. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"
#include "platform.h"

#ifdef _WIN32
#define FMI3_PLATFORM "x86_64-windows"
#else
#define FMI3_PLATFORM "x86_64-linux"
#endif

enum {
    VR_Q_IN = 0,
    VR_PLATE_FORCE = 112,
    VR_P_FACE = 150,
    VR_SCENE = 200,
    VR_H_OVER_DX = 201,
    VR_THREADS = 203,
    VR_Z_FACE = 450,
    VR_N_FACE = 500,
    VR_TIME = 999,
    N_FACE_DEFAULT = 16
};

/* The scene of tests/c/fmi2_client.c: fluid thrown at 40 m/s, the solver
 * fails within the first 0.5 s step. */
static const char BLOW_UP_SCENE[] =
    "name = \"blowup\"\n[resolution]\nreference_depth = 0.5\nh_over_dx = 10.0\n"
    "[time]\nt_end = 1.0\n[domain]\nx = [-0.1, 1.1]\nz = [-0.1, 0.8]\n"
    "[[fluid]]\nx = [0.0, 1.0]\nz = [0.0, 0.5]\nvelocity = [40.0, 0.0]\n"
    "[[wall]]\nx = [-1.0, 2.0]\nz = [-1.0, 0.0]\n[[wall]]\nx = [-1.0, 0.0]\nz = [-1.0, 0.75]\n"
    "[[wall]]\nx = [1.0, 2.0]\nz = [-1.0, 0.75]\n";

#define FMI3_FUNCTIONS(X)                                                                              \
    X(InstantiateCoSimulation) X(FreeInstance) X(SetDebugLogging) X(EnterConfigurationMode)            \
    X(ExitConfigurationMode) X(EnterInitializationMode) X(ExitInitializationMode) X(EnterEventMode)    \
    X(EnterStepMode) X(Terminate) X(Reset) X(GetFloat64) X(SetFloat64) X(GetUInt64) X(SetUInt64)       \
    X(SetInt32) X(SetString) X(DoStep) X(GetFMUState) X(SetFMUState) X(FreeFMUState)                   \
    X(SerializedFMUStateSize) X(SerializeFMUState) X(DeserializeFMUState) X(GetDirectionalDerivative) \
    X(GetOutputDerivatives)

typedef struct {
    void *lib;
#define X(name) fmi3##name##TYPE *name;
    FMI3_FUNCTIONS(X)
#undef X
} Api;

typedef struct {
    const char *dir;
    char token[256], resources[4200], last[512];
    Api api;
    int failures;
} Fmu;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    Fmu *f = (Fmu *)env;
    (void)status;
    (void)category;
    snprintf(f->last, sizeof f->last, "%s", message ? message : "");
}

static int check(Fmu *f, int ok, const char *what) {
    if (!ok) {
        f->failures++;
        fprintf(stderr, "FAIL %s (last message: %s)\n", what, f->last);
    }
    return ok;
}

static int open_fmu(Fmu *f, const char *dir) {
    char path[4200], err[4400], buf[16384];
    const char *g, *e;
    size_t n;
    FILE *fp;
    memset(f, 0, sizeof *f);
    f->dir = dir;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    if (!(fp = fopen(path, "rb"))) {
        fprintf(stderr, "cannot open %s\n", path);
        return -1;
    }
    n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = 0;
    if (!(g = strstr(buf, "instantiationToken=\"")) || !(e = strchr(g + 20, '"')) ||
        (size_t)(e - g - 20) >= sizeof f->token) {
        fprintf(stderr, "no instantiationToken in %s\n", path);
        return -1;
    }
    memcpy(f->token, g + 20, (size_t)(e - g - 20));
    f->token[e - g - 20] = 0;
    if (file_uri(dir, "resources/", f->resources, sizeof f->resources) != 0) return -1;
    snprintf(path, sizeof path, "%s/binaries/%s/weirsph.%s", dir, FMI3_PLATFORM, LIBRARY_EXT);
    if (!(f->api.lib = lib_open(path, err, sizeof err))) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
#define X(name)                                                          \
    {                                                                    \
        void *p = lib_sym(f->api.lib, "fmi3" #name);                     \
        if (!p) {                                                        \
            fprintf(stderr, "%s does not export fmi3" #name "\n", path); \
            return -1;                                                   \
        }                                                                \
        memcpy(&f->api.name, &p, sizeof p);                              \
    }
    FMI3_FUNCTIONS(X)
#undef X
    return 0;
}

static fmi3Instance instantiate(Fmu *f, const char *name, fmi3Boolean event_mode_used) {
    return f->api.InstantiateCoSimulation(name, f->token, f->resources, fmi3False, fmi3False, event_mode_used,
                                          fmi3False, NULL, 0, f, logger, NULL);
}

/* ---- the FMI 3.0 Co-Simulation state machine ----
 *
 * States (FMI 3.0, section 4.2 "State Machine for Co-Simulation", and the
 * common states of section 2.3) that this FMU can be in: Instantiated,
 * Configuration Mode, Initialization Mode, Step Mode, Terminated, and
 * Error (after an fmi3Error that ends the simulation: the FMU's own name
 * for the standard's "restore a state, reset or free" situation). Not
 * reachable, so without a bit: Event Mode (hasEventMode = false),
 * Intermediate Update Mode (no intermediate update callback),
 * Reconfiguration Mode (no tunable structural parameters), Fatal. */
enum { ST_I = 1, ST_K = 2, ST_N = 4, ST_S = 8, ST_T = 16, ST_E = 32, ST_ALL = 63 };
static const char *const PHASE_NAMES[] = {"Instantiated", "Configuration", "Initialization",
                                          "Step",         "Terminated",    "Error"};

enum Op {
    OP_ENTER_CONFIG, OP_EXIT_CONFIG, OP_SET_N_FACE, OP_SET_N_FACE_BAD, OP_GET_N_FACE, OP_GET_UINT64_BAD_N,
    OP_ENTER_INIT, OP_EXIT_INIT, OP_GET_SCALARS, OP_GET_ARRAYS, OP_GET_ARRAYS_BAD_N, OP_SET_Q,
    OP_SET_H_OVER_DX, OP_SET_ARRAY, OP_STEP, OP_STEP_BAD_H, OP_STEP_BAD_T, OP_STEP_PAST_STOP, OP_BLOWUP_STEP,
    OP_TERMINATE, OP_RESET, OP_GET_STATE, OP_SET_STATE, OP_SET_FOREIGN_STATE, OP_FREE_STATE,
    OP_SERIALIZE_ROUNDTRIP, OP_DESERIALIZE_CORRUPT, OP_DESERIALIZE_TRUNCATED, OP_DEBUG_LOGGING,
    OP_ENTER_EVENT_MODE, OP_ENTER_STEP_MODE, OP_DERIVATIVES, N_OPS
};
static const char *const OP_NAMES[N_OPS] = {
    "EnterConfigurationMode", "ExitConfigurationMode", "SetUInt64(n_face)", "SetUInt64(n_face=0|1025)",
    "GetUInt64(n_face)", "GetUInt64(nValues=2)", "EnterInitializationMode", "ExitInitializationMode",
    "GetFloat64(scalars)", "GetFloat64(arrays)", "GetFloat64(arrays,bad nValues)", "SetFloat64(q_in[,nValues=2])",
    "SetFloat64(h_over_dx)", "SetFloat64(z_face|p_face)", "DoStep", "DoStep(h<=0|NaN)", "DoStep(bad t)",
    "DoStep(past stop)", "DoStep(blow-up)", "Terminate", "Reset", "GetFMUState", "SetFMUState",
    "SetFMUState(foreign)", "FreeFMUState", "Serialize+Deserialize", "Deserialize(corrupted)",
    "Deserialize(truncated)", "SetDebugLogging", "EnterEventMode", "EnterStepMode",
    "GetDirectionalDerivative|GetOutputDerivatives"};

/* The states in which the standard allows the function (the first mask),
 * and this FMU's documented deviations (the named exceptions). Within its
 * states a call may still be refused for its arguments (see random_call:
 * nValues, ranges, structural/fixed parameters, stop time, step size). */

/* Exception STATE_FUNCTIONS_ANY_PHASE: fmi3FreeFMUState,
 * fmi3SerializedFMUStateSize, fmi3SerializeFMUState and
 * fmi3DeserializeFMUState work on a state handle or bytes only, not on
 * the instance's simulation; the standard lists them for the super state
 * "FMU State Setable" (Instantiated, Initialization, Step, Terminated),
 * this FMU accepts them also in Configuration Mode and in the error phase.
 * fmi3GetFMUState is also accepted in the error phase (the standard only
 * requires fmi3SetFMUState there, to restore). */
#define EXC_STATE_FUNCTIONS_ANY_PHASE (ST_K | ST_E)
/* Exception GET_IN_CONFIGURATION: see allowed(). */
/* Exception GET_IN_ERROR: after an fmi3Error that ended the simulation
 * values may still be read (the standard: "for debugging purposes"). */
#define EXC_GET_IN_ERROR ST_E
/* Exception NO_EVENT_MODE: hasEventMode = false and instantiation with
 * eventModeUsed is refused, so fmi3EnterEventMode (standard: Step Mode)
 * must not be called and returns fmi3Error; fmi3EnterStepMode (standard:
 * Event Mode) is never reachable. */
/* Exception NO_DERIVATIVES: providesDirectionalDerivatives = false,
 * maxOutputDerivativeOrder = 0: fmi3GetDirectionalDerivative (standard:
 * Initialization, Step, Terminated) and fmi3GetOutputDerivatives
 * (standard: Step, Terminated) return fmi3Error in every state. */
/* Exception STRUCTURAL_IN_INSTANTIATED: the standard asks the importer to
 * enter Configuration Mode to change structural parameters; this FMU
 * (docs/GUIDE.md) also accepts them in Instantiated. */
/* Exception GET_AFTER_SET_IN_STEP_MODE: in Step Mode the standard (section
 * 4.2.1, fmi3Get{VariableType}) does not allow fmi3Get{VariableType} after
 * fmi3Set{VariableType} without fmi3DoStep in between, so that FMUs need
 * not double-buffer; this FMU serves such a Get (the values of the last
 * communication point) and the client, which draws Get and Set in any
 * order, expects fmi3OK. */
/* Exception REFUSAL_KEEPS_STATE: after fmi3Error the standard lets the
 * importer only restore a state, reset or free the instance; this FMU
 * documents that a refused call (wrong state, bad argument, a step past
 * the stop time) changes nothing, and the client checks that and goes on.
 * Only a failure of the simulation (the blow-up step) enters the error
 * phase. */
static int allowed(enum Op op) {
    switch (op) {
    case OP_ENTER_CONFIG: return ST_I; /* Reconfiguration (from Step Mode): no tunable structural parameters */
    case OP_EXIT_CONFIG: return ST_K;
    case OP_ENTER_INIT: return ST_I;
    case OP_EXIT_INIT: return ST_N;
    case OP_STEP:
    case OP_STEP_BAD_H:
    case OP_STEP_BAD_T:
    case OP_STEP_PAST_STOP:
    case OP_BLOWUP_STEP: return ST_S;
    case OP_TERMINATE: return ST_S; /* and Event Mode */
    /* fmi3Get{VariableType}: Initialization Mode, Step Mode, Terminated.
     * Not in Instantiated (its list of allowed calls has only
     * fmi3Set{VariableType}). Configuration Mode: the standard's list
     * there names only fmi3Set{VariableType} and fmi3ExitConfigurationMode;
     * the Reference FMUs' masks and this FMU (docs/GUIDE.md: "where only
     * they are accessible") let the structural parameters be read: the
     * exception GET_IN_CONFIGURATION (values other than structural
     * parameters are refused there, see random_call). */
    case OP_GET_N_FACE:
    case OP_GET_UINT64_BAD_N:
    case OP_GET_SCALARS:
    case OP_GET_ARRAYS:
    case OP_GET_ARRAYS_BAD_N: return ST_K | ST_N | ST_S | ST_T | EXC_GET_IN_ERROR;
    /* fmi3Set{VariableType}: Instantiated, Configuration Mode (structural
     * parameters), Initialization Mode, Step Mode (inputs, tunable
     * parameters). */
    case OP_SET_N_FACE:
    case OP_SET_N_FACE_BAD:
    case OP_SET_Q:
    case OP_SET_H_OVER_DX:
    case OP_SET_ARRAY: return ST_I | ST_K | ST_N | ST_S;
    /* fmi3GetFMUState, fmi3SetFMUState: super state FMU State Setable
     * (read here as Instantiated, Initialization, Step, Terminated:
     * Configuration Mode, whose own list of allowed calls names only
     * fmi3Set{VariableType} and fmi3ExitConfigurationMode, outside it);
     * fmi3SetFMUState also after an error (to restore). */
    case OP_GET_STATE: return ST_I | ST_N | ST_S | ST_T | ST_E /* GetFMUState in E: EXC_STATE_FUNCTIONS_ANY_PHASE */;
    case OP_SET_STATE:
    case OP_SET_FOREIGN_STATE: return ST_I | ST_N | ST_S | ST_T | ST_E;
    case OP_FREE_STATE:
    case OP_SERIALIZE_ROUNDTRIP:
    case OP_DESERIALIZE_CORRUPT:
    case OP_DESERIALIZE_TRUNCATED: return ST_I | ST_N | ST_S | ST_T | EXC_STATE_FUNCTIONS_ANY_PHASE;
    /* fmi3SetDebugLogging, fmi3Reset: every state but Start/End and Fatal. */
    case OP_RESET:
    case OP_DEBUG_LOGGING: return ST_ALL;
    case OP_ENTER_EVENT_MODE: return 0; /* standard: ST_S; NO_EVENT_MODE */
    case OP_ENTER_STEP_MODE: return 0;  /* standard: Event Mode; NO_EVENT_MODE */
    case OP_DERIVATIVES: return 0;      /* standard: ST_N | ST_S | ST_T; NO_DERIVATIVES */
    default: return 0;
    }
}

/* What the client knows of the instance (restored with an FMU state). */
typedef struct {
    int phase;
    double time;
    unsigned n_face;
} Model;

#define MAX_STATES 8
typedef struct {
    fmi3FMUState handle;
    Model model;
} Saved;

typedef struct {
    uint64_t rng;
    Fmu *f;
    fmi3Instance c;
    Model m;
    int blowup;       /* the scene is the blow-up scene */
    int stop_defined; /* of the last fmi3EnterInitializationMode (not part of an FMU state) */
    double stop;
    Saved saved[MAX_STATES];
    int n_saved;
    long calls, refusals;
    int phases;
    char trace[64 * 56];
} Seq;

static uint32_t next_random(uint64_t *s) {
    /* splitmix64 */
    uint64_t z = (*s += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return (uint32_t)((z ^ (z >> 31)) >> 32);
}

static const char *phase_name(int phase) {
    int k;
    for (k = 0; k < 6; k++)
        if (phase == 1 << k) return PHASE_NAMES[k];
    return "?";
}

static void trace(Seq *q, const char *what) {
    size_t len = strlen(q->trace);
    if (len + strlen(what) + 2 < sizeof q->trace) snprintf(q->trace + len, sizeof q->trace - len, " %s", what);
}

static int fail(Seq *q, const char *what) {
    char text[4400];
    snprintf(text, sizeof text, "%s; calls:%s", what, q->trace);
    return check(q->f, 0, text);
}

/* Checks a return code: OK/Warning if want_success, else fmi3Error. */
static int expect(Seq *q, const char *name, fmi3Status got, int want_success) {
    char what[400];
    int ok = want_success ? (got == fmi3OK || got == fmi3Warning) : got == fmi3Error;
    q->calls++;
    q->refusals += !want_success;
    q->phases |= q->m.phase;
    snprintf(what, sizeof what, "%s=%d", name, (int)got);
    trace(q, what);
    if (!ok) {
        snprintf(what, sizeof what, "%s in %s returned %d, the table says %s", name, phase_name(q->m.phase), (int)got,
                 want_success ? "fmi3OK/fmi3Warning" : "fmi3Error");
        fail(q, what);
    }
    return ok;
}

/* After a refused call: where values can be read, the time (and in
 * Configuration Mode n_face) is unchanged. */
static void unchanged(Seq *q, const char *name) {
    fmi3ValueReference vr = VR_TIME, vr_n = VR_N_FACE;
    double t = -1.0;
    fmi3UInt64 n = 0;
    if (q->m.phase == ST_K && (q->f->api.GetUInt64(q->c, &vr_n, 1, &n, 1) != fmi3OK || n != q->m.n_face)) {
        char what[200];
        snprintf(what, sizeof what, "refused %s changed n_face: %llu, expected %u", name, (unsigned long long)n,
                 q->m.n_face);
        fail(q, what);
    }
    if (!(q->m.phase & (ST_N | ST_S | ST_T | ST_E))) return;
    if (q->f->api.GetFloat64(q->c, &vr, 1, &t, 1) != fmi3OK || fabs(t - q->m.time) > 1e-12) {
        char what[200];
        snprintf(what, sizeof what, "refused %s changed the time: %.17g, expected %.17g", name, t, q->m.time);
        fail(q, what);
    }
}

static int expect_op(Seq *q, enum Op op, fmi3Status got, int want_success) {
    int ok = expect(q, OP_NAMES[op], got, want_success);
    if (ok && !want_success) unchanged(q, OP_NAMES[op]);
    return ok;
}

/* The set-up of a fresh (or reset) instance: valid calls in Instantiated. */
static int prologue(Seq *q) {
    fmi3ValueReference vr_scene = VR_SCENE, vr_h = VR_H_OVER_DX, vr_threads = VR_THREADS;
    double hd = 10.0;
    fmi3Int32 one = 1;
    fmi3String scene = q->blowup ? BLOW_UP_SCENE : "tank";
    const Api *a = &q->f->api;
    return expect(q, "SetString(scene)", a->SetString(q->c, &vr_scene, 1, &scene, 1), 1) &&
           expect(q, "SetFloat64(h_over_dx)", a->SetFloat64(q->c, &vr_h, 1, &hd, 1), 1) &&
           expect(q, "SetInt32(threads)", a->SetInt32(q->c, &vr_threads, 1, &one, 1), 1);
}

static int past_stop(const Seq *q, double end) {
    return q->stop_defined && end > q->stop + 1e-6 * (q->stop > 1 ? q->stop : 1);
}

static void random_call(Seq *q) {
    const Api *a = &q->f->api;
    fmi3Instance c = q->c;
    enum Op op = (enum Op)(next_random(&q->rng) % N_OPS);
    int ok, tries;
    fmi3ValueReference vr_n = VR_N_FACE, vr_q = VR_Q_IN, vr_h = VR_H_OVER_DX, vr_z = VR_Z_FACE;
    fmi3Boolean ev = fmi3True, term = fmi3True, early = fmi3True;
    double x = 0.1 * (next_random(&q->rng) % 3), hd = 10.0, last = -1.0, h = 0.001 * (1 + next_random(&q->rng) % 4);
    fmi3Status s;
    for (tries = 0; next_random(&q->rng) % 2 && tries < 16 && !(allowed(op) & q->m.phase); tries++)
        op = (enum Op)(next_random(&q->rng) % N_OPS);
    ok = (allowed(op) & q->m.phase) != 0;
    /* The blow-up scene steps only to fail, the tank never fails: keep each
     * scene to its kind of step. */
    if (op == OP_STEP && q->blowup) op = OP_BLOWUP_STEP;
    if (op == OP_BLOWUP_STEP && !q->blowup) op = OP_STEP;
    switch (op) {
    case OP_ENTER_CONFIG:
        if (expect_op(q, op, a->EnterConfigurationMode(c), ok) && ok) q->m.phase = ST_K;
        break;
    case OP_EXIT_CONFIG:
        if (expect_op(q, op, a->ExitConfigurationMode(c), ok) && ok) q->m.phase = ST_I;
        break;
    case OP_SET_N_FACE: {
        /* A structural parameter (variability fixed): Configuration Mode
         * and (STRUCTURAL_IN_INSTANTIATED) Instantiated only. */
        fmi3UInt64 n = 1 + next_random(&q->rng) % 12;
        int want = ok && (q->m.phase & (ST_I | ST_K));
        if (expect_op(q, op, a->SetUInt64(c, &vr_n, 1, &n, 1), want) && want) q->m.n_face = (unsigned)n;
        break;
    }
    case OP_SET_N_FACE_BAD: {
        fmi3UInt64 n = next_random(&q->rng) % 2 ? 0 : 1025; /* outside min = 1, max = 1024 */
        expect_op(q, op, a->SetUInt64(c, &vr_n, 1, &n, 1), 0);
        break;
    }
    case OP_GET_N_FACE: {
        fmi3UInt64 n = 0;
        if (expect_op(q, op, a->GetUInt64(c, &vr_n, 1, &n, 1), ok) && ok && n != q->m.n_face) {
            char what[120];
            snprintf(what, sizeof what, "n_face = %llu, expected %u", (unsigned long long)n, q->m.n_face);
            fail(q, what);
        }
        break;
    }
    case OP_GET_UINT64_BAD_N: {
        fmi3UInt64 n[2] = {0, 0};
        expect_op(q, op, a->GetUInt64(c, &vr_n, 1, n, 2), 0); /* a scalar: nValues must be 1 */
        break;
    }
    case OP_ENTER_INIT: {
        /* startTime 0 or 0.5 s: the first fmi3DoStep starts there. */
        int defined = next_random(&q->rng) % 2;
        double start = next_random(&q->rng) % 4 == 0 ? 0.5 : 0.0;
        double stop = start + 0.004 * (1 + next_random(&q->rng) % 4);
        s = a->EnterInitializationMode(c, fmi3False, 0.0, start, defined, stop);
        if (expect_op(q, op, s, ok) && ok) {
            q->m.phase = ST_N;
            q->m.time = start;
            q->stop_defined = defined;
            q->stop = stop;
        }
        break;
    }
    case OP_EXIT_INIT:
        if (expect_op(q, op, a->ExitInitializationMode(c), ok) && ok) q->m.phase = ST_S;
        break;
    case OP_GET_SCALARS: {
        /* Not structural parameters: refused in Configuration Mode. */
        fmi3ValueReference vrs[3] = {VR_TIME, VR_PLATE_FORCE, VR_Q_IN};
        double v[3] = {-1, -1, -1};
        int want = ok && q->m.phase != ST_K;
        if (expect_op(q, op, a->GetFloat64(c, vrs, 3, v, 3), want) && want && fabs(v[0] - q->m.time) > 1e-12) {
            char what[120];
            snprintf(what, sizeof what, "time = %.17g, expected %.17g", v[0], q->m.time);
            fail(q, what);
        }
        if (want && !isfinite(v[1])) fail(q, "plate_force not finite");
        break;
    }
    case OP_GET_ARRAYS:
    case OP_GET_ARRAYS_BAD_N: {
        /* p_face, z_face (n_face each), time: nValues = 2 n_face + 1. */
        fmi3ValueReference vrs[3] = {VR_P_FACE, VR_Z_FACE, VR_TIME};
        double v[2 * 12 + 2 * N_FACE_DEFAULT + 4];
        size_t n = 2 * (size_t)q->m.n_face + 1;
        int want = ok && q->m.phase != ST_K && op == OP_GET_ARRAYS;
        if (op == OP_GET_ARRAYS_BAD_N) n = next_random(&q->rng) % 2 ? n - 1 : n + 1;
        if (expect_op(q, op, a->GetFloat64(c, vrs, 3, v, n), want) && want) {
            size_t k;
            for (k = 0; k < n; k++)
                if (!isfinite(v[k])) fail(q, "a p_face/z_face value is not finite");
            if (fabs(v[n - 1] - q->m.time) > 1e-12) fail(q, "time after the arrays differs");
        }
        break;
    }
    case OP_SET_Q: {
        /* An input: Instantiated, Initialization and Step Mode; not a
         * structural parameter, so not in Configuration Mode. */
        double two[2] = {x, x};
        int bad_n = next_random(&q->rng) % 4 == 0; /* a scalar: nValues must be 1 */
        int want = ok && q->m.phase != ST_K && !bad_n;
        expect_op(q, op, bad_n ? a->SetFloat64(c, &vr_q, 1, two, 2) : a->SetFloat64(c, &vr_q, 1, &x, 1), want);
        break;
    }
    case OP_SET_H_OVER_DX: {
        /* A fixed parameter: before initialization (Instantiated,
         * Initialization Mode); not in Configuration Mode. */
        int want = ok && (q->m.phase & (ST_I | ST_N));
        expect_op(q, op, a->SetFloat64(c, &vr_h, 1, &hd, 1), want);
        break;
    }
    case OP_SET_ARRAY: {
        /* z_face is a calculated parameter, p_face an output: never set. */
        fmi3ValueReference vr_p = VR_P_FACE;
        double v[2 * N_FACE_DEFAULT];
        memset(v, 0, sizeof v);
        expect_op(q, op, a->SetFloat64(c, next_random(&q->rng) % 2 ? &vr_z : &vr_p, 1, v, q->m.n_face), 0);
        break;
    }
    case OP_STEP:
        if (past_stop(q, q->m.time + h)) {
            op = OP_STEP_PAST_STOP;
        } else {
            s = a->DoStep(c, q->m.time, h, fmi3False, &ev, &term, &early, &last);
            if (expect_op(q, op, s, ok) && ok) {
                q->m.time += h;
                if (ev || term || early || fabs(last - q->m.time) > 1e-12)
                    fail(q, "fmi3DoStep: eventHandlingNeeded/terminateSimulation/earlyReturn set or "
                            "lastSuccessfulTime wrong");
            }
            break;
        }
        /* fall through */
    case OP_STEP_PAST_STOP:
        /* Standard: computing past a defined stop time returns fmi3Error.
         * Without a stop time it is an ordinary (0.01 s) step. */
        if (q->stop_defined) {
            h = q->stop - q->m.time + 0.002;
            expect_op(q, op, a->DoStep(c, q->m.time, h, fmi3False, &ev, &term, &early, &last), 0);
        } else if (q->blowup) {
            expect_op(q, OP_STEP_BAD_T, a->DoStep(c, q->m.time + 1.0, 0.01, fmi3False, &ev, &term, &early, &last), 0);
        } else {
            h = 0.01;
            s = a->DoStep(c, q->m.time, h, fmi3False, &ev, &term, &early, &last);
            if (expect_op(q, OP_STEP, s, ok) && ok) q->m.time += h;
        }
        break;
    case OP_BLOWUP_STEP:
        /* From t = 0 by 0.5 s the solver fails (the error phase); only that
         * case is predictable. */
        if (q->m.time != 0.0 || q->stop_defined) {
            expect_op(q, OP_STEP_BAD_T, a->DoStep(c, q->m.time + 1.0, 0.5, fmi3False, &ev, &term, &early, &last), 0);
            break;
        }
        expect(q, OP_NAMES[op], a->DoStep(c, 0.0, 0.5, fmi3False, &ev, &term, &early, &last), 0);
        if (ok) q->m.phase = ST_E;
        break;
    case OP_STEP_BAD_H: {
        /* communicationStepSize must be > 0. */
        int k = (int)(next_random(&q->rng) % 3);
        h = k == 0 ? -h : k == 1 ? 0.0 : NAN;
        expect_op(q, op, a->DoStep(c, q->m.time, h, fmi3False, &ev, &term, &early, &last), 0);
        break;
    }
    case OP_STEP_BAD_T:
        /* currentCommunicationPoint must be the FMU's time. */
        expect_op(q, op, a->DoStep(c, q->m.time + 0.5, h, fmi3False, &ev, &term, &early, &last), 0);
        break;
    case OP_TERMINATE:
        if (expect_op(q, op, a->Terminate(c), ok) && ok) q->m.phase = ST_T;
        break;
    case OP_RESET:
        if (expect_op(q, op, a->Reset(c), ok)) {
            q->m.phase = ST_I;
            q->m.time = 0.0;
            q->m.n_face = N_FACE_DEFAULT;
            q->stop_defined = 0;
            prologue(q);
        }
        break;
    case OP_GET_STATE: {
        int i = q->n_saved < MAX_STATES ? q->n_saved : (int)(next_random(&q->rng) % MAX_STATES);
        fmi3FMUState st = NULL;
        if (expect_op(q, op, a->GetFMUState(c, &st), ok) && ok) {
            if (i == q->n_saved) q->n_saved++;
            else expect(q, "FreeFMUState", a->FreeFMUState(c, &q->saved[i].handle), 1);
            q->saved[i].handle = st;
            q->saved[i].model = q->m;
        }
        break;
    }
    case OP_SET_STATE:
        if (q->n_saved > 0) {
            int i = (int)(next_random(&q->rng) % (unsigned)q->n_saved);
            s = a->SetFMUState(c, q->saved[i].handle);
            /* A state taken after a solver failure may not restore (a
             * broken simulation): then nothing changes. */
            if (ok && q->saved[i].model.phase == ST_E && s == fmi3Error) break;
            if (expect_op(q, op, s, ok) && ok) q->m = q->saved[i].model;
        }
        break;
    case OP_SET_FOREIGN_STATE: {
        /* Not a state of this instance. */
        fmi3FMUState foreign = (fmi3FMUState)&x;
        expect_op(q, op, a->SetFMUState(c, foreign), 0);
        break;
    }
    case OP_FREE_STATE:
        if (q->n_saved > 0) {
            int i = (int)(next_random(&q->rng) % (unsigned)q->n_saved);
            if (expect_op(q, op, a->FreeFMUState(c, &q->saved[i].handle), ok) && ok) {
                if (q->saved[i].handle != NULL) fail(q, "fmi3FreeFMUState sets the handle to NULL");
                q->saved[i] = q->saved[--q->n_saved];
            }
        }
        break;
    case OP_SERIALIZE_ROUNDTRIP:
    case OP_DESERIALIZE_CORRUPT:
    case OP_DESERIALIZE_TRUNCATED:
        if (q->n_saved > 0 && q->n_saved < MAX_STATES) {
            int i = (int)(next_random(&q->rng) % (unsigned)q->n_saved);
            size_t n = 0;
            fmi3Byte *buf;
            fmi3FMUState st = NULL;
            int valid = op == OP_SERIALIZE_ROUNDTRIP;
            if (!expect(q, "SerializedFMUStateSize", a->SerializedFMUStateSize(c, q->saved[i].handle, &n), ok) ||
                !ok)
                break;
            if (n == 0) {
                fail(q, "fmi3SerializedFMUStateSize: 0 bytes");
                break;
            }
            buf = (fmi3Byte *)malloc(n);
            if (buf && expect(q, "SerializeFMUState", a->SerializeFMUState(c, q->saved[i].handle, buf, n), 1)) {
                size_t len = n;
                if (op == OP_DESERIALIZE_CORRUPT)
                    buf[next_random(&q->rng) % n] ^= (fmi3Byte)(1u << (next_random(&q->rng) % 8));
                if (op == OP_DESERIALIZE_TRUNCATED) len = next_random(&q->rng) % n; /* 0..n-1 bytes */
                s = a->DeserializeFMUState(c, buf, len, &st);
                if (valid && q->saved[i].model.phase == ST_E && s == fmi3Error) {
                    free(buf);
                    break;
                }
                if (expect_op(q, op, s, valid) && valid) {
                    q->saved[q->n_saved].handle = st;
                    q->saved[q->n_saved].model = q->saved[i].model;
                    q->n_saved++;
                } else if (!valid && st != NULL) {
                    fail(q, "a refused fmi3DeserializeFMUState returned a state");
                }
            }
            free(buf);
        }
        break;
    case OP_DEBUG_LOGGING:
        expect_op(q, op, a->SetDebugLogging(c, next_random(&q->rng) % 2, 0, NULL), 1);
        break;
    case OP_ENTER_EVENT_MODE:
        expect_op(q, op, a->EnterEventMode(c), 0);
        break;
    case OP_ENTER_STEP_MODE:
        expect_op(q, op, a->EnterStepMode(c), 0);
        break;
    case OP_DERIVATIVES: {
        fmi3ValueReference vr_out = VR_PLATE_FORCE;
        double seed = 1.0, sens = 0.0;
        fmi3Int32 order = 1;
        if (next_random(&q->rng) % 2)
            expect_op(q, op, a->GetDirectionalDerivative(c, &vr_out, 1, &vr_q, 1, &seed, 1, &sens, 1), 0);
        else
            expect_op(q, op, a->GetOutputDerivatives(c, &vr_out, 1, &order, &sens, 1), 0);
        break;
    }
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
    int phases = 0, p;
    fmi3Instance bad;
    if (open_fmu(&fmu, b->dir) != 0) return 1;
    /* hasEventMode = false: eventModeUsed is refused at instantiation. */
    bad = instantiate(&fmu, "eventModeUsed", fmi3True);
    check(&fmu, bad == NULL, "fmi3InstantiateCoSimulation with eventModeUsed is refused");
    if (bad) fmu.api.FreeInstance(bad);
    for (k = b->first; k < b->first + b->count && fmu.failures == 0; k++) {
        Seq q;
        int len, i;
        memset(&q, 0, sizeof q);
        q.rng = b->seed * UINT64_C(1000003) + (uint64_t)k;
        q.f = &fmu;
        q.c = instantiate(&fmu, "random", fmi3False);
        if (!check(&fmu, q.c != NULL, "random: fmi3InstantiateCoSimulation")) break;
        q.m.phase = ST_I;
        q.m.n_face = N_FACE_DEFAULT;
        q.blowup = next_random(&q.rng) % 10 == 0;
        prologue(&q);
        len = 4 + (int)(next_random(&q.rng) % 36);
        for (i = 0; i < len && fmu.failures == 0; i++) random_call(&q);
        calls += q.calls;
        refusals += q.refusals;
        phases |= q.phases | q.m.phase;
        fmu.api.FreeInstance(q.c); /* frees its states */
        if (fmu.failures)
            fprintf(stderr, "FAIL random sequence %ld (seed %llu, %s scene)\n", k, (unsigned long long)b->seed,
                    q.blowup ? "blow-up" : "tank");
    }
    fprintf(stderr, "random batch %ld..%ld: %ld calls checked, %ld of them refusals; states reached:", b->first,
            b->first + b->count - 1, calls, refusals);
    for (p = 0; p < 6; p++)
        if (phases & (1 << p)) fprintf(stderr, " %s", PHASE_NAMES[p]);
    fprintf(stderr, "\n");
    return fmu.failures ? 1 : 0;
}

int main(int argc, char **argv) {
    long sequences, batch, first, failed = 0;
    uint64_t seed;
    stdout_binary();
    if (argc < 4) {
        fprintf(stderr, "usage: %s UNPACKED_FMU_DIR SEED SEQUENCES [BATCH]\n", argv[0]);
        return 2;
    }
    seed = strtoull(argv[2], NULL, 10);
    sequences = atol(argv[3]);
    batch = argc > 4 ? atol(argv[4]) : 250;
    if (batch < 1) batch = 1;
    for (first = 0; first < sequences; first += batch) {
        Batch b;
        char what[64];
        b.dir = argv[1];
        b.seed = seed;
        b.first = first;
        b.count = first + batch > sequences ? sequences - first : batch;
        snprintf(what, sizeof what, "random batch %ld..%ld", first, first + b.count - 1);
        if (run_isolated(random_batch, &b, 120, what) != 0) {
            failed++;
            fprintf(stderr, "FAIL %s (seed %llu)\n", what, (unsigned long long)seed);
        }
    }
    fprintf(stderr, "fmi3_random: %ld sequences (seed %llu) in batches of %ld: %ld batches failed\n", sequences,
            (unsigned long long)seed, batch, failed);
    return failed ? 1 : 0;
}
