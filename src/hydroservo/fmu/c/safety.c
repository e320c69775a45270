/* The safety layer (a hardware watchdog, plausibility checks, a force limit, IEC 60204-1
 * stop categories) on the computer's words: a C port of hydroservo.computer.safety,
 * operation for operation; docs/safety.md has the reasoning. */

#include "safety.h"

#define WORD_MASK 0777777LL
#define SIGN_BIT 0400000LL

static int64_t to_word(int64_t x) { return x & WORD_MASK; }

static int64_t to_signed(int64_t w)
{
    w &= WORD_MASK;
    return (w & SIGN_BIT) ? w - (WORD_MASK + 1) : w;
}

static int64_t tad(int64_t a, int64_t b) { return ((a & WORD_MASK) + (b & WORD_MASK)) & WORD_MASK; }

static int64_t negate(int64_t w) { return tad((w & WORD_MASK) ^ WORD_MASK, 1); }

static int is_negative(int64_t w) { return (w & SIGN_BIT) != 0; }

static int64_t lrss(int64_t w, int64_t n)
{
    if (n > 18)
        n = 18;
    return to_word(to_signed(w) >> n);
}

void safety_initial(int64_t *state)
{
    for (int k = 0; k < SAFETY_STATE_SIZE; k++)
        state[k] = 0;
    state[S_CATEGORY] = -1;
    state[S_TRIP_UPDATE] = -1;
    state[S_VALVE_ON] = 1;
    state[S_LAST_WORD] = 023774; /* SCALCM(0) on channel 2: the command at rest */
}

static void trip(int64_t *state, const int64_t *cfg, int64_t fault)
{
    int64_t category = cfg[C_CATEGORY + fault];
    if (state[S_FAULT] == 0) {
        state[S_FAULT] = fault;
        state[S_TRIP_UPDATE] = state[S_UPDATE];
        state[S_HELD_WORD] = state[S_LAST_WORD];
    }
    if (state[S_CATEGORY] < 0 || category < state[S_CATEGORY]) {
        state[S_CATEGORY] = category;
        if (category == STOP_1)
            state[S_STOP_LEFT] = cfg[C_STOP_UPDATES];
        else if (category == STOP_0)
            state[S_VALVE_ON] = 0;
    }
}

static int above(int64_t mag, int64_t limit)
{
    int64_t d = tad(mag, negate(limit));
    return d != 0 && !is_negative(d);
}

static int64_t mag_word(int64_t w)
{
    int64_t s = to_signed(w);
    return to_word(s < 0 ? -s : s);
}

void safety_update(int64_t *state, const int64_t *cfg, int ran, int64_t adrb, int finite,
                   int64_t da_word, int64_t *word, int64_t *valve_on)
{
    state[S_UPDATE] += 1;
    if (cfg[C_ENABLED] == 0) {
        if (ran)
            state[S_LAST_WORD] = da_word;
        *word = state[S_LAST_WORD];
        *valve_on = 1;
        return;
    }
    if (ran) {
        state[S_MISSES] = 0;
    } else {
        state[S_MISSES] += 1;
        if (state[S_MISSES] >= cfg[C_WATCHDOG_MISSES])
            trip(state, cfg, FAULT_WATCHDOG);
    }
    if (ran) {
        int64_t force = lrss(negate(to_word(adrb)), cfg[C_READ_SHIFT]);
        int64_t mag = mag_word(force);
        int64_t fault = 0;
        if (!finite)
            fault = FAULT_NOT_FINITE;
        else if (!above(cfg[C_RAIL], mag))
            fault = FAULT_SATURATED;
        else if (above(mag, cfg[C_RANGE]))
            fault = FAULT_OUT_OF_RANGE;
        else if (above(mag_word(tad(force, negate(state[S_LAST_FORCE]))), cfg[C_JUMP])
                 && state[S_UPDATE] > 1)
            fault = FAULT_JUMP;
        else if (above(mag, cfg[C_LIMIT]))
            fault = FAULT_FORCE_LIMIT;
        if (force == state[S_LAST_FORCE]) {
            state[S_SAME] += 1;
            int64_t moved = mag_word(tad(da_word & 07777, negate(state[S_CMD_AT_SAME] & 07777)));
            if (fault == 0 && state[S_SAME] >= cfg[C_STUCK_UPDATES]
                && above(mag, cfg[C_STUCK_FLOOR]) && !above(cfg[C_STUCK_MOTION], moved))
                fault = FAULT_STUCK;
        } else {
            state[S_SAME] = 0;
            state[S_CMD_AT_SAME] = da_word;
        }
        state[S_LAST_FORCE] = force;
        if (fault != 0)
            trip(state, cfg, fault);
        if (state[S_CATEGORY] < 0)
            state[S_LAST_WORD] = da_word;
    }
    int64_t category = state[S_CATEGORY];
    if (category < 0) {
        *word = state[S_LAST_WORD];
        *valve_on = 1;
        return;
    }
    if (category == STOP_1) {
        if (state[S_STOP_LEFT] > 0)
            state[S_STOP_LEFT] -= 1;
        else
            state[S_VALVE_ON] = 0;
    }
    *word = state[S_HELD_WORD];
    *valve_on = state[S_VALVE_ON];
}

void safety_motion_check(int64_t *state, const int64_t *cfg, int64_t error, int64_t tach)
{
    if (cfg[C_ENABLED] == 0)
        return;
    if (cfg[C_FOLLOW] > 0 && above(mag_word(error), cfg[C_FOLLOW]))
        trip(state, cfg, FAULT_FOLLOWING);
    if (cfg[C_SPEED] > 0 && above(mag_word(tach), cfg[C_SPEED]))
        trip(state, cfg, FAULT_OVERSPEED);
}
