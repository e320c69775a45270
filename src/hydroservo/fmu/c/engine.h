/* The engine's update in C (engine.c): its state and the FEEL settings it reads. */
#ifndef HYDROSERVO_ENGINE_H
#define HYDROSERVO_ENGINE_H

#include <stdint.h>

#include "feel.h"
#include "model_sizes.h"
#include "safety.h"

#define CONTROLLER_NONE 0
#define CONTROLLER_FEEL 1
#define CONTROLLER_FEEL2 2

typedef struct {
    double z[NZ];          /* the augmented state [x; u; 1] */
    int mode;
    int known;             /* g0, dg0, s0 hold the guards of mode at z */
    int finite;            /* z passed the divergence test since it was written */
    int jumped;            /* an input changed since the last update */
    double gbuf[6][MAXG];
    double *g0, *dg0, *s0, *g1, *dg1, *s1;
    double pending;        /* the D/A value of the last update (computation delay) */
    long k;                /* updates done */
    int64_t adc;           /* the last A/D count */
    int64_t mem[FEEL_N_VARIABLES];
    int64_t ext[FEEL2_N_EXT];
    int64_t io[FEEL2_IO_SIZE];  /* FEEL's slots, then FEEL2's two D/A words */
    int64_t safety[SAFETY_STATE_SIZE];
    int64_t last_count;    /* the force count of the last update (the A/D stuck fault) */
    int64_t dumped;        /* 0, 1 the supply cut (spool at null), 2 the lines equalised */
} engine_state;

typedef struct {
    double lb_per_count, rad_per_count, hum_lb, hum_hz, adc_offset_counts;
    double tach_rad_s_per_count, valve_mA_per_count;  /* FEEL2's software loops */
    int64_t cfg[SAFETY_CFG_SIZE];                      /* FEEL2's safety layer */
    int64_t fault, fault_step, fault_every;            /* sim.faults' codes */
    int64_t force_shift, read_shift, shftp, switches, adc_bits;
    int delay;
} feel_settings;

int engine_initial_mode(double *z);
void engine_start(engine_state *st);
void engine_input(engine_state *st, int index, double value);
void engine_update(engine_state *st, const feel_settings *fs);
int engine_advance(engine_state *st);
void engine_copy(engine_state *to, const engine_state *from);
double engine_output(const engine_state *st, int r);

#endif
