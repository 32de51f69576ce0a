/* gate: an upstream reservoir with a PI-controlled sluice gate, as a small
 * FMI 2.0 Co-Simulation FMU (model identifier "gate"), for coupling to
 * weirsph (docs/GUIDE.md, "Coupling").
 *
 *   reservoir   dV/dt = Q_up(t) - q_gate * B,   level = V / A
 *   flood       Q_up(t) = Q_base + (Q_peak - Q_base) * sin(pi tau)^shape,
 *               tau = (t - t_start) / duration in [0, 1], Q_base outside
 *   gate        q_pi   = q_base + kp * e + ki * integral(e),  e = level - setpoint
 *               q_cmd  = q_pi - k_head * max(weir_head - head_max, 0)
 *                        (downstream override: weirsph's weir_head)
 *               q_gate = clamp(q_cmd, 0, min(q_max, cd_a * sqrt(2 g (level - upstream_level))))
 *                        (submerged orifice against weirsph's upstream_level)
 *
 * The release is held over each communication step (zero-order hold, what
 * the flume receives), so the reservoir loses exactly what weirsph gets;
 * the reservoir and the flood are integrated in `substeps` explicit Euler
 * substeps inside fmi2DoStep; the integral of e is updated per substep with
 * conditional anti-windup. The new release for the next step is computed at
 * the end of fmi2DoStep from the state then and the inputs set before it.
 * The gate is closed before the first step (q_gate = 0 after
 * initialization), so every master feeds the flume the same first step.
 *
 * Parameters are checked at fmi2ExitInitializationMode: a non-finite value,
 * a negative flood, a duration <= 0 or a shape <= 0 is an fmi2Error with a
 * message through the logger (the ensemble's "bad hydrograph" rows).
 * Deterministic: no clock, no randomness, no threads.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{5f0c7d52-3a4e-4c1b-9a57-6a8e2b0c1d14}"

enum {
    /* parameters (Real) */
    VR_SETPOINT = 0, VR_KP, VR_KI, VR_AREA, VR_WIDTH, VR_Q_BASE, VR_Q_MAX, VR_HEAD_MAX,
    VR_K_HEAD, VR_LEVEL0, VR_FLOOD_BASE, VR_FLOOD_PEAK, VR_FLOOD_START, VR_FLOOD_DURATION,
    VR_FLOOD_SHAPE, VR_CD_A, N_PARAMS,
    /* inputs (Real) */
    VR_WEIR_HEAD = 20, VR_UPSTREAM_LEVEL = 21,
    /* outputs (Real) */
    VR_Q_GATE = 30, VR_LEVEL = 31, VR_Q_UP = 32, VR_VOLUME = 33, VR_INTEGRAL = 34,
    /* parameter (Integer) */
    VR_SUBSTEPS = 40
};

static const double defaults[N_PARAMS] = {
    1.0,  /* setpoint (m) */
    0.5,  /* kp (m/s) */
    0.25, /* ki (1/s * m/s) */
    2.0,  /* area (m2) */
    1.0,  /* width (m) */
    0.2,  /* q_base (m2/s) */
    0.45, /* q_max (m2/s) */
    0.3,  /* head_max (m) */
    2.0,  /* k_head (m/s) */
    1.0,  /* level0 (m) */
    0.2,  /* flood_base (m3/s) */
    0.35, /* flood_peak (m3/s) */
    0.5,  /* flood_start (s) */
    3.0,  /* flood_duration (s) */
    2.0,  /* flood_shape (-) */
    0.15, /* cd_a (m) */
};

typedef struct {
    fmi2CallbackFunctions cb;
    fmi2String name;
    double p[N_PARAMS];
    int substeps;
    double weir_head, upstream_level;
    double volume, integral, q_gate, time;
    int initialized;
} Gate;

static void logmsg(Gate *g, fmi2Status s, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* the message is the format string itself (masters that do not expand
     * varargs, like fmpy's ctypes logger, show it as is): double any '%' */
    char msg[1024];
    size_t j = 0;
    for (size_t i = 0; buf[i] && j + 2 < sizeof msg; i++) {
        if (buf[i] == '%') msg[j++] = '%';
        msg[j++] = buf[i];
    }
    msg[j] = 0;
    if (g->cb.logger)
        g->cb.logger(g->cb.componentEnvironment, g->name, s, s == fmi2Error ? "logStatusError" : "logInfo", msg);
}

static double flood(const Gate *g, double t) {
    const double *p = g->p;
    double tau = (t - p[VR_FLOOD_START]) / p[VR_FLOOD_DURATION];
    if (tau <= 0.0 || tau >= 1.0) return p[VR_FLOOD_BASE];
    return p[VR_FLOOD_BASE] + (p[VR_FLOOD_PEAK] - p[VR_FLOOD_BASE]) * pow(sin(M_PI * tau), p[VR_FLOOD_SHAPE]);
}

static double level(const Gate *g) { return g->volume / g->p[VR_AREA]; }

/* q_cmd before the clamp, and the clamp's upper bound */
static double command(const Gate *g, double e, double integral, double *upper) {
    const double *p = g->p;
    double dh = level(g) - g->upstream_level;
    double orifice = dh > 0.0 ? p[VR_CD_A] * sqrt(2.0 * 9.81 * dh) : 0.0;
    *upper = orifice < p[VR_Q_MAX] ? orifice : p[VR_Q_MAX];
    double over = g->weir_head - p[VR_HEAD_MAX];
    return p[VR_Q_BASE] + p[VR_KP] * e + p[VR_KI] * integral - p[VR_K_HEAD] * (over > 0.0 ? over : 0.0);
}

static double release(const Gate *g) {
    double upper, e = level(g) - g->p[VR_SETPOINT];
    double q = command(g, e, g->integral, &upper);
    if (q > upper) q = upper;
    if (q < 0.0) q = 0.0;
    return q;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    (void)c; (void)on; (void)n; (void)cats;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String loc,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)loc; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, GUID) != 0) return NULL;
    Gate *g = calloc(1, sizeof *g);
    if (!g) return NULL;
    if (cb) g->cb = *cb;
    g->name = name ? strdup(name) : strdup("gate");
    memcpy(g->p, defaults, sizeof defaults);
    g->substeps = 20;
    g->weir_head = 0.0;
    g->upstream_level = 0.0;
    return g;
}

void fmi2FreeInstance(fmi2Component c) {
    Gate *g = c;
    if (!g) return;
    free((void *)g->name);
    free(g);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Gate *)c)->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Gate *g = c;
    static const char *names[N_PARAMS] = {"setpoint", "kp", "ki", "area", "width", "q_base", "q_max",
        "head_max", "k_head", "level0", "flood_base", "flood_peak", "flood_start", "flood_duration",
        "flood_shape", "cd_a"};
    for (int i = 0; i < N_PARAMS; i++)
        if (!isfinite(g->p[i])) {
            logmsg(g, fmi2Error, "%s is not finite (%g)", names[i], g->p[i]);
            return fmi2Error;
        }
    if (g->p[VR_FLOOD_BASE] < 0.0 || g->p[VR_FLOOD_PEAK] < 0.0) {
        logmsg(g, fmi2Error, "bad hydrograph: flood_base %g and flood_peak %g must be >= 0 (m3/s)",
               g->p[VR_FLOOD_BASE], g->p[VR_FLOOD_PEAK]);
        return fmi2Error;
    }
    if (!(g->p[VR_FLOOD_DURATION] > 0.0) || !(g->p[VR_FLOOD_SHAPE] > 0.0)) {
        logmsg(g, fmi2Error, "bad hydrograph: flood_duration %g (s) and flood_shape %g must be > 0",
               g->p[VR_FLOOD_DURATION], g->p[VR_FLOOD_SHAPE]);
        return fmi2Error;
    }
    if (!(g->p[VR_AREA] > 0.0) || !(g->p[VR_WIDTH] > 0.0) || !(g->p[VR_LEVEL0] >= 0.0) || g->substeps < 1) {
        logmsg(g, fmi2Error, "area %g and width %g must be > 0, level0 %g >= 0, substeps %d >= 1",
               g->p[VR_AREA], g->p[VR_WIDTH], g->p[VR_LEVEL0], g->substeps);
        return fmi2Error;
    }
    g->volume = g->p[VR_LEVEL0] * g->p[VR_AREA];
    g->integral = 0.0;
    /* closed until the first step: the release over the first step is 0,
     * which is also what a master that starts every connection at 0 (fmpy's
     * SSP master) feeds the flume; the PI law opens it at the end of it */
    g->q_gate = 0.0;
    g->initialized = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    Gate *g = c;
    memcpy(g->p, defaults, sizeof defaults);
    g->substeps = 20;
    g->weir_head = g->upstream_level = 0.0;
    g->volume = g->integral = g->q_gate = g->time = 0.0;
    g->initialized = 0;
    return fmi2OK;
}

static int get_real(Gate *g, fmi2ValueReference vr, double *v) {
    if (vr < N_PARAMS) *v = g->p[vr];
    else if (vr == VR_WEIR_HEAD) *v = g->weir_head;
    else if (vr == VR_UPSTREAM_LEVEL) *v = g->upstream_level;
    else if (vr == VR_Q_GATE) *v = g->q_gate;
    else if (vr == VR_LEVEL) *v = level(g);
    else if (vr == VR_Q_UP) *v = flood(g, g->time);
    else if (vr == VR_VOLUME) *v = g->volume;
    else if (vr == VR_INTEGRAL) *v = g->integral;
    else return 0;
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Gate *g = c;
    for (size_t i = 0; i < n; i++)
        if (!get_real(g, vr[i], &v[i])) {
            logmsg(g, fmi2Error, "fmi2GetReal: unknown value reference %u", vr[i]);
            return fmi2Error;
        }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Gate *g = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < N_PARAMS) {
            if (g->initialized) {
                logmsg(g, fmi2Error, "fmi2SetReal: parameter %u is fixed after initialization", vr[i]);
                return fmi2Error;
            }
            g->p[vr[i]] = v[i];
        } else if (vr[i] == VR_WEIR_HEAD) g->weir_head = v[i];
        else if (vr[i] == VR_UPSTREAM_LEVEL) g->upstream_level = v[i];
        else {
            logmsg(g, fmi2Error, "fmi2SetReal: value reference %u is not settable", vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Gate *g = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_SUBSTEPS) return fmi2Error;
        v[i] = g->substeps;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Gate *g = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_SUBSTEPS || g->initialized) return fmi2Error;
        g->substeps = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c; (void)vr; (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)c; (void)s; (void)n;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)c; (void)s; (void)b; (void)n;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)c; (void)b; (void)n; (void)s;
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                        fmi2Real df[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)df;
    return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v;
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer o[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v;
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Gate *g = c;
    (void)noSetPrior;
    if (!g->initialized || !(h > 0.0)) return fmi2Error;
    const double *p = g->p;
    const double dt = h / g->substeps;
    const double out = g->q_gate * p[VR_WIDTH]; /* held over the step */
    for (int k = 0; k < g->substeps; k++) {
        double tm = t + (k + 0.5) * dt;
        g->volume += (flood(g, tm) - out) * dt;
        if (g->volume < 0.0) g->volume = 0.0;
        /* conditional anti-windup: integrate unless saturated and e pushing further */
        double upper, e = level(g) - p[VR_SETPOINT];
        double q = command(g, e, g->integral, &upper);
        if (!((q >= upper && e > 0.0) || (q <= 0.0 && e < 0.0))) g->integral += e * dt;
    }
    g->time = t + h;
    g->q_gate = release(g);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Gate *g = c;
    if (k == fmi2LastSuccessfulTime) { *v = g->time; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
