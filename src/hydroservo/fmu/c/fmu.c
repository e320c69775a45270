/* The FMI 2.0 co-simulation interface of the hydroservo FMU (docs/fmu.md).
 *
 * Written for hydroservo; the standard headers fmi2Functions.h, fmi2FunctionTypes.h and
 * fmi2TypesPlatform.h beside it are the Modelica Association's FMI 2.0.1 headers
 * (2-clause BSD), copied from fmpy 0.3.32's c-code folder.
 *
 * Time advances in whole updates of the engine (H_STEP, the computer's update interval):
 * a doStep runs every update whose instant falls in (t, t + h]; a communication point
 * between two updates shows the last update's values, held, and inputs set there act at
 * the next update. Inputs set at an update's instant act at that update (its computation
 * is made again with them), as an engine schedule event at that step does. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "engine.h"
#include "fmu_vars.h"

enum { S_INSTANTIATED, S_INIT, S_STEPPING, S_TERMINATED, S_ERROR };

typedef struct {
    engine_state st, saved;
    double r[N_REAL];
    fmi2Integer i[N_INT];
    fmi2Boolean b[N_BOOL];
    int state;
    int dirty;             /* an input changed since the last update */
    int64_t rate_applied;  /* the rate command FEEL holds */
    double applied[N_REAL]; /* the inputs' values last written into z */
    double time;
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
} instance;

static void say(instance *c, fmi2Status status, const char *category, const char *fmt, ...)
{
    char text[512];
    va_list ap;
    if (c == NULL || c->cb.logger == NULL)
        return;
    if (status == fmi2OK && !c->logging)
        return;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", text);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String categories[])
{
    (void)n;
    (void)categories;
    ((instance *)comp)->logging = on;
    return fmi2OK;
}

static void reset_values(instance *c)
{
    for (int k = 0; k < N_REAL; k++)
        c->r[k] = REAL_START[k];
    for (int k = 0; k < N_INT; k++)
        c->i[k] = INT_START[k];
    for (int k = 0; k < N_BOOL; k++)
        c->b[k] = BOOL_START[k];
    c->state = S_INSTANTIATED;
    c->dirty = 0;
    c->time = 0.0;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    (void)location;
    (void)visible;
    if (functions == NULL)
        return NULL;
    instance *c = calloc(1, sizeof *c);
    if (c == NULL)
        return NULL;
    c->cb = *functions;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "hydroservo");
    c->logging = logging;
    if (type != fmi2CoSimulation) {
        say(c, fmi2Error, "logStatusError", "this FMU is for co-simulation only");
        free(c);
        return NULL;
    }
    if (guid == NULL || strcmp(guid, FMU_GUID) != 0) {
        say(c, fmi2Error, "logStatusError", "wrong GUID %s (this FMU's is %s)",
            guid ? guid : "(none)", FMU_GUID);
        free(c);
        return NULL;
    }
    reset_values(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) { free(comp); }

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    instance *c = comp;
    (void)tol_defined;
    (void)tol;
    (void)stop_defined;
    (void)stop;
    if (start != 0.0) {
        say(c, fmi2Error, "logStatusError", "the FMU starts at t = 0 (asked %g)", start);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    ((instance *)comp)->state = S_INIT;
    return fmi2OK;
}

/* The settings FEEL reads, from the (tunable) parameters. */
static void feel_settings_of(const instance *c, feel_settings *fs)
{
#if CONTROLLER != CONTROLLER_NONE
    memset(fs, 0, sizeof *fs);
    fs->lb_per_count = c->r[VR_LB_PER_COUNT];
    fs->rad_per_count = c->r[VR_RAD_PER_COUNT];
    fs->hum_lb = c->r[VR_HUM_LB];
    fs->hum_hz = c->r[VR_HUM_HZ];
    fs->adc_offset_counts = c->r[VR_ADC_OFFSET_COUNTS];
    fs->force_shift = c->i[VR_FORCE_SHIFT];
    fs->read_shift = c->i[VR_READ_SHIFT];
    fs->shftp = c->i[VR_SHFTP];
    fs->switches = c->i[VR_SWITCHES];
    fs->adc_bits = c->i[VR_ADC_BITS];
#ifdef VR_DELAY
    fs->delay = c->b[VR_DELAY];
#endif
#if CONTROLLER == CONTROLLER_FEEL2
    fs->tach_rad_s_per_count = c->r[VR_TACH_PER_COUNT];
    fs->valve_mA_per_count = c->r[VR_VALVE_PER_COUNT];
    for (int k = 0; k < N_INT; k++)
        if (INT_CFG_INDEX[k] >= 0)
            fs->cfg[INT_CFG_INDEX[k]] = c->i[k];
    fs->fault = c->i[VR_FAULT];
    fs->fault_step = c->i[VR_FAULT_UPDATE];
    fs->fault_every = c->i[VR_FAULT_EVERY];
#endif
#else
    (void)c;
    memset(fs, 0, sizeof *fs);
#endif
}

/* A parameter's value the FMU cannot run: the message, or NULL. */
static const char *refused(const instance *c, char *text, size_t size)
{
#if CONTROLLER == CONTROLLER_FEEL2
    if (!(c->r[VR_TACH_PER_COUNT] > 0) || !(c->r[VR_VALVE_PER_COUNT] > 0)) {
        snprintf(text, size, "tach_rad_s_per_count and valve_mA_per_count must be > 0");
        return text;
    }
    for (int k = 0; k < N_INT; k++) {
        if (INT_EXT_INDEX[k] < 0)
            continue;
        if (c->i[k] < -131072 || c->i[k] > 131071) {
            snprintf(text, size, "%s = %d does not fit an 18-bit signed word", INT_NAMES[k],
                     (int)c->i[k]);
            return text;
        }
        if (INT_EXT_INDEX[k] == FEEL2_MODE
            && (c->i[k] < 0 || c->i[k] > 7 || !(c->i[k] & FEEL2_SW_LOOPS) != !FEEL2_LOOPS)) {
            snprintf(text, size, "FEEL2_MODE = %d: 0 .. 7, the loops' bit (4) as exported "
                     "(%s)", (int)c->i[k], FEEL2_LOOPS ? "on" : "off");
            return text;
        }
        if (INT_EXT_INDEX[k] == FEEL2_FREF && c->i[k] < 1) {
            snprintf(text, size, "FEEL2_FREF = %d: the laws' reference must be >= 1",
                     (int)c->i[k]);
            return text;
        }
    }
    if (c->i[VR_FAULT] < 0 || c->i[VR_FAULT] > 11 || c->i[VR_FAULT] == 7) {
        snprintf(text, size, "fault = %d: a fault code 0 .. 11 of sim.faults.FAULTS; 7, the "
                 "noise burst, is not modelled (its draws are numpy's)", (int)c->i[VR_FAULT]);
        return text;
    }
    if (c->i[VR_FAULT_UPDATE] < 0 || c->i[VR_FAULT_EVERY] < 1) {
        snprintf(text, size, "fault_update must be >= 0 and fault_every >= 1");
        return text;
    }
    if (c->i[VR_SAFETY_0] < 0 || c->i[VR_SAFETY_0] > 1) {
        snprintf(text, size, "SAFETY_ENABLED = %d: 1 on, 0 off", (int)c->i[VR_SAFETY_0]);
        return text;
    }
#endif
#if CONTROLLER != CONTROLLER_NONE
    if (!(c->r[VR_LB_PER_COUNT] > 0) || !(c->r[VR_RAD_PER_COUNT] > 0)) {
        snprintf(text, size, "lb_per_count and rad_per_count must be > 0");
        return text;
    }
    if (!isfinite(c->r[VR_HUM_LB]) || !isfinite(c->r[VR_HUM_HZ])
        || !isfinite(c->r[VR_ADC_OFFSET_COUNTS])) {
        snprintf(text, size, "hum_lb, hum_hz and adc_offset_counts must be finite");
        return text;
    }
    const int shifts[] = {VR_FORCE_SHIFT, VR_READ_SHIFT, VR_SHFTP};
    for (int k = 0; k < 3; k++)
        if (c->i[shifts[k]] < 0 || c->i[shifts[k]] > 17) {
            snprintf(text, size, "%s = %d: a shift of the 18-bit word, 0 .. 17",
                     INT_NAMES[shifts[k]], (int)c->i[shifts[k]]);
            return text;
        }
    if (c->i[VR_ADC_BITS] < 2 || c->i[VR_ADC_BITS] > 18 - c->i[VR_READ_SHIFT]) {
        snprintf(text, size, "adc_bits = %d: must be 2 .. %d (the count shifted left by "
                 "read_shift must fit the 18-bit buffer)", (int)c->i[VR_ADC_BITS],
                 18 - (int)c->i[VR_READ_SHIFT]);
        return text;
    }
    if (c->i[VR_SWITCHES] < 0 || c->i[VR_SWITCHES] > 0777777) {
        snprintf(text, size, "switches = %d: an 18-bit word, 0 .. 262143", (int)c->i[VR_SWITCHES]);
        return text;
    }
    if (c->i[VR_RATE_COMMAND] < 0 || c->i[VR_RATE_COMMAND] > 0377777) {
        snprintf(text, size, "rate_command = %d: COMRAT counts, 0 .. 131071 (the rate "
                 "generator holds a positive rate only, as scaling.feel_memory)",
                 (int)c->i[VR_RATE_COMMAND]);
        return text;
    }
    for (int k = 0; k < N_INT; k++)
        if (INT_MEM_INDEX[k] >= 0 && (c->i[k] < -131072 || c->i[k] > 131071)) {
            snprintf(text, size, "%s = %d does not fit an 18-bit signed word", INT_NAMES[k],
                     (int)c->i[k]);
            return text;
        }
#else
    (void)c;
    (void)text;
    (void)size;
#endif
    return NULL;
}

static void apply_inputs(instance *c)
{
    /* Written when they change only, as the engine's schedule events: the transition's
     * rows of the held inputs are the identity to round-off, which the engine keeps. */
    for (int k = 0; k < N_REAL; k++)
        if (REAL_INPUT_INDEX[k] >= 0 && c->r[k] != c->applied[k]) {
            engine_input(&c->st, REAL_INPUT_INDEX[k], c->r[k]);
            c->applied[k] = c->r[k];
        }
#if CONTROLLER != CONTROLLER_NONE
    /* The operator deposits a new rate: COMRAT, and INC which FEEL's rate hold steps by. */
    if (c->i[VR_RATE_COMMAND] != c->rate_applied) {
        c->rate_applied = c->i[VR_RATE_COMMAND];
        c->st.mem[FEEL_INC] = c->rate_applied & 0777777;
        if (c->st.io[FEEL_IO_CYCLE] > 0) /* before the first cycle, START steps COMRAT by INC */
            c->st.mem[FEEL_COMRAT] = c->rate_applied & 0777777;
    }
#endif
    c->dirty = 0;
}

static void refresh_outputs(instance *c)
{
    for (int k = 0; k < N_REAL; k++)
        if (REAL_OUT_ROW[k] >= 0)
            c->r[k] = engine_output(&c->st, REAL_OUT_ROW[k]);
    for (int k = 0; k < N_INT; k++) {
        int src = INT_OUT_SRC[k];
        if (src == OUT_NONE)
            continue;
        if (src >= 0)
            c->i[k] = (fmi2Integer)c->st.io[src];
        else if (src == OUT_DA2_COUNT)
            c->i[k] = (fmi2Integer)feel_da_count(c->st.io[FEEL_IO_DA2]);
        else if (src == OUT_ADC_COUNT)
            c->i[k] = (fmi2Integer)c->st.adc;
        else if (src == OUT_MODE)
            c->i[k] = c->st.mode;
    }
    for (int k = 0; k < N_BOOL; k++)
        if (BOOL_OUT_SRC[k] == OUT_CONTACT)
            c->b[k] = MODE_CONTACT[c->st.mode] == 1;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    instance *c = comp;
    char text[256];
    feel_settings fs;
    if (c->state != S_INIT)
        return fmi2Error;
    if (refused(c, text, sizeof text)) {
        say(c, fmi2Error, "logStatusError", "%s", text);
        c->state = S_ERROR;
        return fmi2Error;
    }
    memset(&c->st, 0, sizeof c->st);
    c->st.z[NZ - 1] = 1.0;
    for (int k = 0; k < N_REAL; k++)
        if (REAL_INPUT_INDEX[k] >= 0)
            c->st.z[REAL_INPUT_INDEX[k]] = c->applied[k] = c->r[k];
#if CONTROLLER != CONTROLLER_NONE
    for (int k = 0; k < N_INT; k++) {
        if (INT_MEM_INDEX[k] >= 0)
            c->st.mem[INT_MEM_INDEX[k]] = c->i[k] & 0777777;
        if (INT_EXT_INDEX[k] >= 0)
            c->st.ext[INT_EXT_INDEX[k]] = c->i[k] & 0777777;
    }
    c->rate_applied = c->i[VR_RATE_COMMAND];
    c->st.mem[FEEL_INC] = c->rate_applied & 0777777;
#endif
    engine_start(&c->st);
    engine_copy(&c->saved, &c->st);
    feel_settings_of(c, &fs);
    engine_update(&c->st, &fs);
    refresh_outputs(c);
    c->dirty = 0;
    c->time = 0.0;
    c->state = S_STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    ((instance *)comp)->state = S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    reset_values(comp);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)
{
    instance *c = comp;
    char text[256];
    feel_settings fs;
    (void)no_prior;
    if (c->state != S_STEPPING) {
        say(c, fmi2Error, "logStatusError", "doStep outside the stepping state");
        return fmi2Error;
    }
    if (!(h >= 0.0) || !isfinite(t + h)) {
        say(c, fmi2Error, "logStatusError", "doStep(%g, %g): a step >= 0 is needed", t, h);
        return fmi2Error;
    }
    if (refused(c, text, sizeof text)) {
        say(c, fmi2Error, "logStatusError", "%s", text);
        c->state = S_ERROR;
        return fmi2Error;
    }
    feel_settings_of(c, &fs);
    /* Inputs set at the instant of the last update act at that update: made again. */
    if (c->dirty && fabs(t - c->st.k * H_STEP) <= 1e-6 * H_STEP) {
        engine_copy(&c->st, &c->saved);
        apply_inputs(c);
        engine_update(&c->st, &fs);
    }
    long k_end = (long)floor((t + h) / H_STEP + 1e-6);
    while (c->st.k < k_end) {
        int stopped = engine_advance(&c->st);
        if (stopped == 2) {
            say(c, fmi2Error, "logStatusError", "the nonlinear plant stopped at t = %.4g s: the "
                "vane left its travel (a stop was overrun)", c->st.k * H_STEP);
            c->state = S_ERROR;
            return fmi2Error;
        }
        if (stopped) {
            say(c, fmi2Error, "logStatusError", "the simulation diverged at t = %.4g s (a state "
                "passed 1e12): the loop is unstable with these parameters", c->st.k * H_STEP);
            c->state = S_ERROR;
            return fmi2Error;
        }
        if (c->st.k == k_end)
            engine_copy(&c->saved, &c->st);
        apply_inputs(c);
        engine_update(&c->st, &fs);
    }
    refresh_outputs(c);
    c->time = t + h;
    return fmi2OK;
}

/* ------------------------------------------------------------------ values */

static fmi2Status settable(instance *c, int kind, const char *name)
{
    if (kind == K_INPUT || kind == K_TUNABLE)
        return fmi2OK;
    if (kind == K_FIXED && (c->state == S_INSTANTIATED || c->state == S_INIT))
        return fmi2OK;
    say(c, fmi2Error, "logStatusError", "%s cannot be set %s", name,
        kind == K_FIXED ? "after initialization (a fixed parameter)"
        : kind == K_CONST ? "(a constant of the model, baked in at export: export again "
                            "with --set)" : "(an output)");
    return fmi2Error;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[])
{
    instance *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_REAL)
            return fmi2Error;
        value[k] = c->r[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[])
{
    instance *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_INT)
            return fmi2Error;
        value[k] = c->i[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[])
{
    instance *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_BOOL)
            return fmi2Error;
        value[k] = c->b[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[])
{
    (void)comp;
    (void)vr;
    (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[])
{
    instance *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_REAL || settable(c, REAL_KIND[vr[k]], REAL_NAMES[vr[k]]) != fmi2OK)
            return fmi2Error;
        if (REAL_KIND[vr[k]] == K_INPUT && !isfinite(value[k])) {
            say(c, fmi2Error, "logStatusError", "%s = %g: an input must be finite",
                REAL_NAMES[vr[k]], value[k]);
            return fmi2Error;
        }
        if (REAL_KIND[vr[k]] == K_INPUT && c->r[vr[k]] != value[k])
            c->dirty = 1;
        c->r[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[])
{
    instance *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_INT || settable(c, INT_KIND[vr[k]], INT_NAMES[vr[k]]) != fmi2OK)
            return fmi2Error;
        if (INT_KIND[vr[k]] == K_INPUT && c->i[vr[k]] != value[k])
            c->dirty = 1;
        c->i[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[])
{
    instance *c = comp;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_BOOL || settable(c, BOOL_KIND[vr[k]], BOOL_NAMES[vr[k]]) != fmi2OK)
            return fmi2Error;
        c->b[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[])
{
    (void)comp;
    (void)vr;
    (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}

/* ------------------------------------------------------------------ not supported */

static fmi2Status unsupported(fmi2Component comp, const char *what)
{
    say(comp, fmi2Error, "logStatusError", "%s is not supported by this FMU", what);
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{ (void)s; return unsupported(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{ (void)s; return unsupported(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{ (void)s; return unsupported(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{ (void)s; (void)n; return unsupported(c, "fmi2SerializedFMUstateSize"); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{ (void)s; (void)b; (void)n; return unsupported(c, "fmi2SerializeFMUstate"); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s)
{ (void)s; (void)b; (void)n; return unsupported(c, "fmi2DeSerializeFMUstate"); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[])
{ (void)vr; (void)n; (void)order; (void)value; return unsupported(c, "input derivatives"); }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[], fmi2Real value[])
{ (void)vr; (void)n; (void)order; (void)value; return unsupported(c, "output derivatives"); }
fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{ (void)s; (void)value; return unsupported(c, "fmi2GetStatus"); }
fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    if (s != fmi2LastSuccessfulTime)
        return unsupported(comp, "this fmi2GetRealStatus kind");
    *value = ((instance *)comp)->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{ (void)s; (void)value; return unsupported(c, "fmi2GetIntegerStatus"); }
fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s != fmi2Terminated)
        return unsupported(comp, "this fmi2GetBooleanStatus kind");
    *value = ((instance *)comp)->state == S_ERROR;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{ (void)s; (void)value; return unsupported(c, "fmi2GetStringStatus"); }
