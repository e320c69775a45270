/* The safety layer (safety.c): hydroservo.computer.safety's cfg and state layouts. */
#ifndef HYDROSERVO_SAFETY_H
#define HYDROSERVO_SAFETY_H

#include <stdint.h>

enum { FAULT_NONE, FAULT_WATCHDOG, FAULT_NOT_FINITE, FAULT_SATURATED, FAULT_OUT_OF_RANGE,
       FAULT_STUCK, FAULT_JUMP, FAULT_FORCE_LIMIT, FAULT_FOLLOWING, FAULT_OVERSPEED,
       N_SAFETY_FAULTS };
enum { STOP_0, STOP_1, STOP_2 };
enum { C_ENABLED, C_WATCHDOG_MISSES, C_LIMIT, C_RANGE, C_RAIL, C_STUCK_UPDATES,
       C_STUCK_MOTION, C_STUCK_FLOOR, C_JUMP, C_STOP_UPDATES, C_READ_SHIFT, C_CATEGORY,
       C_FOLLOW = C_CATEGORY + N_SAFETY_FAULTS, C_SPEED, SAFETY_CFG_SIZE };
enum { S_FAULT, S_CATEGORY, S_TRIP_UPDATE, S_UPDATE, S_MISSES, S_LAST_WORD, S_HELD_WORD,
       S_LAST_FORCE, S_SAME, S_CMD_AT_SAME, S_VALVE_ON, S_STOP_LEFT, SAFETY_STATE_SIZE };

void safety_initial(int64_t *state);
void safety_update(int64_t *state, const int64_t *cfg, int ran, int64_t adrb, int finite,
                   int64_t da_word, int64_t *word, int64_t *valve_on);
void safety_motion_check(int64_t *state, const int64_t *cfg, int64_t error, int64_t tach);

#endif
