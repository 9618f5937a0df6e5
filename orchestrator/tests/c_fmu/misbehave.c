/*
 * A test FMU that misbehaves on purpose, for the tests of how a run ends (tests/runs_*.rs):
 * at its `act_at`-th fmi2DoStep (1-based; never if < 1) it does what `action` says:
 *   0 nothing             1 returns fmi2Error (with a logged message)
 *   2 calls exit(0)       3 hangs (sleeps for ever)
 *   4 crashes (SIGSEGV)   5 returns fmi2Discard with fmi2Terminated = true (a legal early end,
 *                           FMI 2.0 §4.2.3, like the Reference FMU Stair)
 *   6 returns fmi2Discard without terminating
 *   7 calls abort()       8 logs a message whose format is "%s %n" with no arguments, then
 *                           steps normally (a broken format string, as some exported FMUs have)
 *   9 hangs in fmi2EnterInitializationMode (whatever act_at says)
 *  10 completes the step, then returns fmi2Discard with fmi2Terminated = true and the last
 *     successful time t + h (the step's results are valid: FMI 3.0's terminateSimulation after
 *     a completed step, which the Reference FMU Stair does, in FMI 2.0 terms)
 *  11 from this step on, every step runs "asynchronously": fmi2DoStep returns fmi2Pending and
 *     fmi2GetStatus(fmi2DoStepStatus) reports fmi2Pending 20 times, then fmi2OK (the step done)
 *  12 returns 42, which is not an fmi2Status
 *  14 returns fmi2Pending, and fmi2GetStatus(fmi2DoStepStatus) says fmi2Pending for ever (an
 *     asynchronous step that never ends)
 *  13 logs a message with the status 9 (not an fmi2Status), then steps normally
 * and every fmi2DoStep first sleeps `sleep_us` microseconds (a slow FMU, for interrupts).
 *
 * Value references: 0 y (Real output, the time), 1 steps (Integer output, completed steps),
 * 2 action, 3 act_at, 4 sleep_us (Integer parameters).
 *
 * Built with -DTYPES_PLATFORM='"x86_64-weird"' its fmi2GetTypesPlatform is not "default".
 */
#define _POSIX_C_SOURCE 200809L
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../../../fmi2-import/tests/c_fmu/fmi2_types.h"

#define GUID "{orchestrator-test-misbehave}"

typedef struct {
    double time;
    int steps, action, act_at, sleep_us, terminated, pending;
} Data;

typedef struct {
    Data d;
    fmi2CallbackFunctions cb;
    char name[64];
} Model;

#define M ((Model *)c)

#define HAVE_GET_STATUS
#include "../../../fmi2-import/tests/c_fmu/fmi2_boilerplate.h"

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *f, fmi2Boolean visible, fmi2Boolean loggingOn) {
    Model *m;
    (void)resources; (void)visible; (void)loggingOn;
    if (f == NULL || f->logger == NULL || f->allocateMemory == NULL) return NULL;
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) return NULL;
    m = f->allocateMemory(1, sizeof(Model));
    if (!m) return NULL;
    m->cb = *f;
    strncpy(m->name, name ? name : "", sizeof m->name - 1);
    m->d.act_at = -1;
    return m;
}

void fmi2FreeInstance(fmi2Component c) { if (c) M->cb.freeMemory(c); }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    if (M->d.action == 9) {
        for (;;) {
            struct timespec forever = {1000, 0};
            nanosleep(&forever, NULL);
        }
    }
    return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        if (vr[i] != 0) return bad_vr(c, "Real", vr[i]);
        v[i] = M->d.time;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    (void)v;
    return n == 0 ? fmi2OK : bad_vr(c, "settable Real", vr[0]);
}

static int *integer(fmi2Component c, fmi2ValueReference vr) {
    switch (vr) {
    case 1: return &M->d.steps;
    case 2: return &M->d.action;
    case 3: return &M->d.act_at;
    case 4: return &M->d.sleep_us;
    default: return NULL;
    }
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        int *p = integer(c, vr[i]);
        if (!p) return bad_vr(c, "Integer", vr[i]);
        v[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    size_t i;
    for (i = 0; i < n; ++i) {
        int *p = integer(c, vr[i]);
        if (!p || vr[i] == 1) return bad_vr(c, "settable Integer", vr[i]);
        *p = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)v;
    return n == 0 ? fmi2OK : bad_vr(c, "Boolean", vr[0]);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)v;
    return n == 0 ? fmi2OK : bad_vr(c, "Boolean", vr[0]);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)v;
    return n == 0 ? fmi2OK : bad_vr(c, "String", vr[0]);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)v;
    return n == 0 ? fmi2OK : bad_vr(c, "String", vr[0]);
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
    if (M->d.sleep_us > 0) {
        struct timespec pause = {M->d.sleep_us / 1000000, (long)(M->d.sleep_us % 1000000) * 1000};
        nanosleep(&pause, NULL);
    }
    if (M->d.action == 11 && M->d.act_at >= 1 && M->d.steps + 1 >= M->d.act_at) {
        M->d.time = t + h;
        M->d.steps += 1;
        M->d.pending = 20;
        return fmi2Pending;
    }
    if (M->d.steps + 1 == M->d.act_at) {
        switch (M->d.action) {
        case 1:
            M->cb.logger(M->cb.componentEnvironment, M->name, fmi2Error, "logStatusError",
                         "injected error in step %d", M->d.act_at);
            return fmi2Error;
        case 2:
            exit(0);
        case 3:
            for (;;) {
                struct timespec forever = {1000, 0};
                nanosleep(&forever, NULL);
            }
        case 4:
            /* A real invalid access (a raise() would be swallowed by the Rust runtime's
             * SIGSEGV handler, which only handles stack overflows). */
            *(volatile int *)(size_t)M->d.steps = 1;
            return fmi2Fatal;
        case 5:
            M->d.terminated = 1;
            return fmi2Discard;
        case 6:
            return fmi2Discard;
        case 7:
            abort();
        case 10:
            M->d.time = t + h;
            M->d.steps += 1;
            M->d.terminated = 1;
            return fmi2Discard;
        case 12:
            return (fmi2Status)42;
        case 14:
            M->d.pending = -1;
            return fmi2Pending;
        case 13:
            M->cb.logger(M->cb.componentEnvironment, M->name, (fmi2Status)9, "logAll",
                         "logged with status 9");
            break;
        case 8:
            /* Deliberately broken: the format asks for arguments that are not there. */
            M->cb.logger(M->cb.componentEnvironment, M->name, fmi2Warning, "logStatusWarning",
                         "%s %n");
            break;
        default:
            break;
        }
    }
    M->d.time = t + h;
    M->d.steps += 1;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = M->d.time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = M->d.terminated ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    if (s != fmi2DoStepStatus) return fmi2Discard;
    if (M->d.pending != 0) {
        if (M->d.pending > 0) M->d.pending -= 1;
        *v = fmi2Pending;
    } else {
        *v = fmi2OK;
    }
    return fmi2OK;
}
