/*
 * Tiny FMI 2.0 Co-Simulation models for the orchestrator tests and benchmark, selected at
 * compile time with -DMODEL_SOURCE, -DMODEL_GAIN or -DMODEL_INTEGRATOR (one .so each), and three
 * "Reference-FMU-sized" models for the second benchmark system, -DMODEL_RF_VANDERPOL,
 * -DMODEL_RF_LAG and -DMODEL_RF_INTEGRATOR: like the Reference FMUs' fixed-step solver, their
 * fmi2DoStep integrates with `substeps` explicit Euler sub-steps of h/substeps, so that one step
 * of each costs about what a Reference FMU's does (three of them: ~0.07 us per step in a C loop).
 *
 * Value references (a model declares only the ones it uses in its modelDescription.xml):
 *   0 u        Real input          (gain, integrator)
 *   1 y        Real output         source: k*sin(time) + y0      (no inputs)
 *                                  gain: hold ? 0 : k*u + offset (direct feedthrough of u, offset, hold)
 *                                  integrator: y0 + integral of k*u (explicit Euler, no feedthrough)
 *   2 k        Real parameter (1)
 *   3 fail_at  Real parameter (-1) fmi2DoStep returns fmi2Error, with a logged message, once t >= fail_at >= 0
 *  13 max_h    Real parameter (0) fmi2DoStep refuses a step longer than |max_h| > 0, doing nothing:
 *              fmi2Discard if max_h > 0, fmi2Error (with a logged message) if max_h < 0
 *   4 steps    Integer output      number of fmi2DoStep calls
 *   5 positive Boolean output      y > 0
 *   6 hold     Boolean input       (gain, integrator)
 *   7 offset   Integer input       (gain)
 *   8 last_h   Real output         the last communication step size
 *   9 y0       Real parameter (0)
 *  10 mode     Integer parameter (1), declared as an Enumeration (off=1, slow=2, fast=5); only
 *              stored and read back
 *  11 substeps Integer parameter (10) Euler sub-steps per fmi2DoStep (RF models only)
 *  12 calls    Integer, read-only and not declared in any modelDescription.xml: the number of
 *              fmi2Get* / fmi2Set* calls made so far on all instances of this binary (the read
 *              itself included), so that tests can count the exchange calls of a master
 *
 * The RF models (u, y, k, y0, substeps declared):
 *   rf_vanderpol   x0' = x1, x1' = k*(1 - x0^2)*x1 - x0, x0(0) = y0 (2), x1(0) = 0; y = x0; no inputs
 *   rf_lag         x' = (u - x)/0.1, x(0) = y0; y = k*u + x (direct feedthrough of u)
 *   rf_integrator  x' = k*u, x(0) = y0; y = x (no feedthrough)
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* Shared with the importer's test FMU; relative to this file, so any `cc models.c` finds it. */
#include "../../../fmi2-import/tests/c_fmu/fmi2_types.h"

#if defined(MODEL_SOURCE)
#define GUID "{orchestrator-test-source}"
#elif defined(MODEL_GAIN)
#define GUID "{orchestrator-test-gain}"
#elif defined(MODEL_INTEGRATOR)
#define GUID "{orchestrator-test-integrator}"
#elif defined(MODEL_RF_VANDERPOL)
#define GUID "{orchestrator-test-rf_vanderpol}"
#elif defined(MODEL_RF_LAG)
#define GUID "{orchestrator-test-rf_lag}"
#elif defined(MODEL_RF_INTEGRATOR)
#define GUID "{orchestrator-test-rf_integrator}"
#else
#error "define MODEL_SOURCE, MODEL_GAIN, MODEL_INTEGRATOR or MODEL_RF_*"
#endif

#if defined(MODEL_RF_VANDERPOL) || defined(MODEL_RF_LAG) || defined(MODEL_RF_INTEGRATOR)
#define RF_MODEL 1
/* Calibrated so that a plain C loop over rf_vanderpol -> rf_lag -> rf_integrator costs about
 * 0.07 us per step on the project's 2-core VM, like three Reference FMUs. */
#ifndef RF_SUBSTEPS
#define RF_SUBSTEPS 10
#endif
#define RF_LAG_TAU 0.1
#endif

typedef struct {
    double time, u, state, k, fail_at, last_h, y0, state2, max_h;
    int steps, hold, offset, mode, substeps;
} Data;

typedef struct {
    Data d;
    fmi2CallbackFunctions cb;
    char name[64];
} Model;

#define M ((Model *)c)

/* Value reference 12 (see above); one counter per loaded binary. */
static long exchange_calls;

#include "../../../fmi2-import/tests/c_fmu/fmi2_boilerplate.h"

static double output_y(const Model *m) {
#if defined(MODEL_SOURCE)
    return m->d.k * sin(m->d.time) + m->d.y0;
#elif defined(MODEL_RF_LAG)
    return m->d.k * m->d.u + m->d.state;
#elif defined(MODEL_GAIN)
    return m->d.hold ? 0.0 : m->d.k * m->d.u + m->d.offset;
#else
    return m->d.state;
#endif
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *f, fmi2Boolean visible, fmi2Boolean loggingOn) {
    Model *m;
    (void)resources; (void)visible; (void)loggingOn;
    if (f == NULL || f->logger == NULL || f->allocateMemory == NULL) return NULL;
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) {
        f->logger(f->componentEnvironment, name, fmi2Error, "logStatusError", "bad type or GUID %s", guid ? guid : "");
        return NULL;
    }
    m = f->allocateMemory(1, sizeof(Model));
    if (!m) return NULL;
    m->cb = *f;
    strncpy(m->name, name ? name : "", sizeof m->name - 1);
    m->d.k = 1.0;
    m->d.fail_at = -1.0;
    m->d.mode = 1;
#if defined(RF_MODEL)
    m->d.substeps = RF_SUBSTEPS;
#endif
#if defined(MODEL_RF_VANDERPOL)
    m->d.y0 = 2.0;
#endif
    return m;
}

void fmi2FreeInstance(fmi2Component c) { if (c) M->cb.freeMemory(c); }

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    M->d.state = M->d.y0;
    M->d.state2 = 0.0;
    return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    size_t i;
    ++exchange_calls;
    for (i = 0; i < n; ++i) {
        switch (vr[i]) {
        case 0: v[i] = M->d.u; break;
        case 1: v[i] = output_y(M); break;
        case 2: v[i] = M->d.k; break;
        case 3: v[i] = M->d.fail_at; break;
        case 8: v[i] = M->d.last_h; break;
        case 9: v[i] = M->d.y0; break;
        case 13: v[i] = M->d.max_h; break;
        default: return bad_vr(c, "Real", vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    size_t i;
    ++exchange_calls;
    for (i = 0; i < n; ++i) {
        switch (vr[i]) {
        case 0: M->d.u = v[i]; break;
        case 2: M->d.k = v[i]; break;
        case 3: M->d.fail_at = v[i]; break;
        case 9: M->d.y0 = v[i]; break;
        case 13: M->d.max_h = v[i]; break;
        default: return bad_vr(c, "settable Real", vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    size_t i;
    ++exchange_calls;
    for (i = 0; i < n; ++i) {
        if (vr[i] == 4) v[i] = M->d.steps;
        else if (vr[i] == 12) v[i] = (fmi2Integer)exchange_calls;
        else if (vr[i] == 7) v[i] = M->d.offset;
        else if (vr[i] == 10) v[i] = M->d.mode;
        else if (vr[i] == 11) v[i] = M->d.substeps;
        else return bad_vr(c, "Integer", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    size_t i;
    ++exchange_calls;
    for (i = 0; i < n; ++i) {
        if (vr[i] == 7) M->d.offset = v[i];
        else if (vr[i] == 10) M->d.mode = v[i];
        else if (vr[i] == 11 && v[i] > 0) M->d.substeps = v[i];
        else return bad_vr(c, "settable Integer", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    size_t i;
    ++exchange_calls;
    for (i = 0; i < n; ++i) {
        if (vr[i] == 5) v[i] = output_y(M) > 0.0;
        else if (vr[i] == 6) v[i] = M->d.hold;
        else return bad_vr(c, "Boolean", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    size_t i;
    ++exchange_calls;
    for (i = 0; i < n; ++i) {
        if (vr[i] == 6) M->d.hold = v[i] != 0;
        else return bad_vr(c, "settable Boolean", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)v;
    ++exchange_calls;
    return n ? bad_vr(c, "String", vr[0]) : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)v;
    ++exchange_calls;
    return n ? bad_vr(c, "String", vr[0]) : fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)c; (void)s; (void)size;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte out[], size_t size) {
    (void)c; (void)s; (void)out; (void)size;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte in[], size_t size, fmi2FMUstate *s) {
    (void)c; (void)in; (void)size; (void)s;
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    if (M->d.fail_at >= 0 && t >= M->d.fail_at - 1e-12) {
        M->cb.logger(M->cb.componentEnvironment, M->name, fmi2Error, "logStatusError",
                     "injected failure at t=%g", t);
        return fmi2Error;
    }
    if (M->d.max_h != 0.0 && h > fabs(M->d.max_h) * (1.0 + 1e-12)) {
        if (M->d.max_h > 0.0) return fmi2Discard;
        M->cb.logger(M->cb.componentEnvironment, M->name, fmi2Error, "logStatusError",
                     "step %g longer than %g", h, -M->d.max_h);
        return fmi2Error;
    }
#if defined(MODEL_INTEGRATOR)
    if (!M->d.hold) M->d.state += M->d.k * M->d.u * h;
#elif defined(RF_MODEL)
    {
        /* The Reference FMUs' fixed-step solver: explicit Euler sub-steps up to t + h. */
        const int n = M->d.substeps;
        const double hs = h / n;
        double x0 = M->d.state, x1 = M->d.state2;
        const double k = M->d.k, u = M->d.u;
        int i;
        (void)x1; (void)u; (void)k;
        for (i = 0; i < n; ++i) {
#if defined(MODEL_RF_VANDERPOL)
            const double d0 = x1, d1 = k * (1.0 - x0 * x0) * x1 - x0;
            x0 += hs * d0;
            x1 += hs * d1;
#elif defined(MODEL_RF_LAG)
            x0 += hs * (u - x0) / RF_LAG_TAU;
#else
            x0 += hs * k * u;
#endif
        }
        M->d.state = x0;
        M->d.state2 = x1;
    }
#endif
    M->d.time = t + h;
    M->d.last_h = h;
    M->d.steps += 1;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = M->d.time;
    return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { (void)c; (void)s; *v = 0; return fmi2OK; }
