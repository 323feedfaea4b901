/* The FMI 3.0 interface (Co-Simulation and Model Exchange) of the 7-DOF car of car7.h. The
   heights' first derivatives are inputs of their own (der(road_*), value references 110 ..),
   declared as derivatives of the heights: set after the heights, they hold for the next step. */
#include "fmi3Functions.h"
#include "car7.h"

#define VR_DH 110

typedef struct {
    Car7 *car;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Instance;

static void log_error(Instance *in, const char *message) {
    if (in->log) in->log(in->env, fmi3Error, "logStatusError", message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

static Instance *instantiate(fmi3String token, fmi3InstanceEnvironment env,
                             fmi3LogMessageCallback log) {
    if (strcmp(token, "{car7-fmi3-0001}") != 0) return NULL;
    Instance *in = calloc(1, sizeof(Instance));
    if (!in) return NULL;
    in->car = car7_new();
    in->env = env;
    in->log = log;
    return in;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean logging,
                                         fmi3Boolean eventMode, fmi3Boolean earlyReturn,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update) {
    (void)name, (void)resources, (void)visible, (void)logging, (void)eventMode;
    (void)earlyReturn, (void)required, (void)nRequired, (void)update;
    return instantiate(token, env, log);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token,
                                          fmi3String resources, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log) {
    (void)name, (void)resources, (void)visible, (void)logging;
    return instantiate(token, env, log);
}

void fmi3FreeInstance(fmi3Instance i) {
    Instance *in = i;
    if (!in) return;
    free(in->car);
    free(in);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stopDefined,
                                       fmi3Float64 stop) {
    (void)tolDefined, (void)tol, (void)stopDefined, (void)stop;
    ((Instance *)i)->car->t = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    Instance *in = i;
    if (!car7_initialise(in->car)) {
        log_error(in, "the stiffness matrix is singular: no static equilibrium");
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance i) { (void)i; return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 v[], size_t nv) {
    Instance *in = i;
    if (nv != nvr) return fmi3Error;
    for (size_t j = 0; j < nvr; j++) {
        if (vr[j] == 999) v[j] = in->car->t;
        else if (!car7_get(in->car, vr[j], &v[j])) {
            log_error(in, "fmi3GetFloat64: unknown value reference");
            return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 v[], size_t nv) {
    Instance *in = i;
    if (nv != nvr) return fmi3Error;
    for (size_t j = 0; j < nvr; j++) {
        if (vr[j] >= VR_DH && vr[j] < VR_DH + 4) {
            in->car->dh[vr[j] - VR_DH] = v[j];
            in->car->has_dh = 1;
        } else if (!car7_set(in->car, vr[j], v[j])) {
            log_error(in, "fmi3SetFloat64: not a parameter or input");
            return fmi3Error;
        }
    }
    return fmi3OK;
}

/* Co-Simulation */

fmi3Status fmi3DoStep(fmi3Instance i, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noPrior,
                      fmi3Boolean *eventNeeded, fmi3Boolean *terminate, fmi3Boolean *early,
                      fmi3Float64 *last) {
    (void)noPrior;
    Instance *in = i;
    *eventNeeded = fmi3False;
    *terminate = fmi3False;
    *early = fmi3False;
    if (fabs(t - in->car->t) > 1e-9 * (1.0 + fabs(t))) {
        log_error(in, "fmi3DoStep: the communication point is not the FMU's time");
        return fmi3Error;
    }
    if (car7_fault(t)) {
        log_error(in, "injected fault: the step from t >= 0.5 s fails");
        return fmi3Error;
    }
    car7_advance(in->car, h);
    *last = in->car->t;
    return fmi3OK;
}

/* Model Exchange */

fmi3Status fmi3EnterEventMode(fmi3Instance i) { (void)i; return fmi3OK; }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance i, fmi3Boolean *needed, fmi3Boolean *terminate,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextDefined, fmi3Float64 *next) {
    (void)i;
    *needed = *terminate = *nominalsChanged = *valuesChanged = *nextDefined = fmi3False;
    *next = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance i) { (void)i; return fmi3OK; }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance i, fmi3Boolean noPrior,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminate) {
    (void)i, (void)noPrior;
    *enterEventMode = *terminate = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance i, fmi3Float64 t) {
    Instance *in = i;
    if (car7_fault(t)) {
        log_error(in, "injected fault: time t >= 0.5 s is refused");
        return fmi3Error;
    }
    in->car->t = t;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance i, const fmi3Float64 x[], size_t n) {
    Instance *in = i;
    if (n != NX) return fmi3Error;
    memcpy(in->car->x, x, sizeof in->car->x);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance i, fmi3Float64 x[], size_t n) {
    Instance *in = i;
    if (n != NX) return fmi3Error;
    memcpy(x, in->car->x, sizeof in->car->x);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance i, fmi3Float64 dx[], size_t n) {
    Instance *in = i;
    if (n != NX) return fmi3Error;
    double d[4], dd[4];
    car7_road(in->car, in->car->t, d, dd);
    car7_derivative(in->car, in->car->x, d, dd, dx);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance i, fmi3Float64 z[], size_t n) {
    (void)i, (void)z;
    return n == 0 ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance i, size_t *n) {
    (void)i;
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance i, size_t *n) {
    (void)i;
    *n = NX;
    return fmi3OK;
}
