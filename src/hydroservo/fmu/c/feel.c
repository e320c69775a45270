/* FEEL (and FEEL2, below), the PDP-9 fine-motion program, on 18-bit words: a C port of
 * hydroservo.computer.feel and hydroservo.computer.pdp9 (written once, by hand, operation
 * for operation; the hydroservo test suite checks it bit for bit against the Python port,
 * tests/fmu/test_feel_c.py). The A/D and the update around the cycle follow
 * hydroservo.computer.interface (adc_reading, adrb_word, feel_update).
 *
 * Words are held in int64_t, as the Python port's numpy arrays hold them: every result is
 * reduced to 0 .. 0777777. */

#include "feel.h"

#include <math.h>

#define WORD_MASK 0777777LL
#define SIGN_BIT 0400000LL
#define WORD_BITS 18
#define DA_FIELD_MASK 07777LL
#define DA_CHANNEL_UNIT 010000LL
#define SCALCM_OFFSET 03774LL
#define SCALCM_MASK 07774LL
#define DA_ZERO_LEVEL (SCALCM_OFFSET >> 2)
#define RELAY_SELECT_MASK 0777LL
#define MAX_POSITIVE 0377777LL
#define MIN_NEGATIVE 0400000LL

static int64_t to_word(int64_t x) { return x & WORD_MASK; }

static int64_t to_signed(int64_t w)
{
    w &= WORD_MASK;
    return (w & SIGN_BIT) ? w - (WORD_MASK + 1) : w;
}

static int64_t tad(int64_t a, int64_t b) { return ((a & WORD_MASK) + (b & WORD_MASK)) & WORD_MASK; }

static int64_t cma(int64_t w) { return (w & WORD_MASK) ^ WORD_MASK; }

static int64_t negate(int64_t w) { return tad(cma(w), 1); }

static int is_negative(int64_t w) { return (w & SIGN_BIT) != 0; }

/* EAE GSM: magnitude; the hardware's one's complement for a negative word. */
static int64_t gsm(int64_t w, int ones_complement, int *link)
{
    w &= WORD_MASK;
    if (w & SIGN_BIT) {
        *link = 1;
        return ones_complement ? (w ^ WORD_MASK) : negate(w);
    }
    *link = 0;
    return w;
}

/* LRSS n: arithmetic right shift (floor division by 2**n). */
static int64_t lrss(int64_t w, int64_t n)
{
    if (n > WORD_BITS)
        n = WORD_BITS;
    return to_word(to_signed(w) >> n);
}

/* LLSS n with an empty MQ (FEEL's only use). */
static int64_t llss(int64_t w, int64_t n)
{
    w &= WORD_MASK;
    if (n <= WORD_BITS)
        return (w << n) & WORD_MASK;
    if (n < 2 * WORD_BITS)
        return ((w & SIGN_BIT) ? WORD_MASK : 0) >> (2 * WORD_BITS - n) & WORD_MASK;
    return (w & SIGN_BIT) ? WORD_MASK : 0;
}

static int64_t scalcm(int64_t w) { return tad(w, SCALCM_OFFSET) & SCALCM_MASK & WORD_MASK; }

static int64_t da_word(int64_t channel, int64_t field) { return tad(to_word(channel * DA_CHANNEL_UNIT), field); }

int64_t feel_da_count(int64_t field) { return ((field & DA_FIELD_MASK) >> 2) - DA_ZERO_LEVEL; }

static int64_t sign_magnitude(int64_t w, int ones_complement)
{
    int link;
    int64_t mag = gsm(w, ones_complement, &link);
    return link ? tad(mag, SIGN_BIT) : mag;
}

static int outside_deadband(int64_t x, int64_t deadband, int ones)
{
    int link;
    int64_t mag = gsm(x, ones, &link);
    int64_t d = tad(mag, negate(deadband));
    return d != 0 && !is_negative(d);
}

/* FLIMIT / RLIMIT: the reduced x (stored back by the caller) and the limited value. */
static int64_t soft_limit(int64_t x, int64_t deadband, int64_t limit, int64_t *limited)
{
    if (!is_negative(x)) {
        x = tad(x, negate(deadband));
        *limited = is_negative(tad(x, negate(limit))) ? x : to_word(limit);
        return x;
    }
    x = tad(x, deadband);
    *limited = is_negative(tad(x, limit)) ? negate(limit) : x;
    return x;
}

static int64_t clamp_word(int64_t x, int64_t limit)
{
    if (!is_negative(x))
        return is_negative(tad(x, negate(limit))) ? to_word(x) : to_word(limit);
    return is_negative(tad(x, limit)) ? negate(limit) : to_word(x);
}

static int64_t saturating_add(int64_t eiteen, int64_t uprate)
{
    int64_t s = tad(eiteen, uprate);
    int e_neg = is_negative(eiteen), u_neg = is_negative(uprate);
    if (!e_neg && !u_neg && is_negative(s))
        return MAX_POSITIVE;
    if (e_neg && u_neg && !is_negative(s))
        return MIN_NEGATIVE;
    return s;
}

void feel_start(int64_t *mem, int64_t *io)
{
    mem[FEEL_COMRAT] = 0;
    mem[FEEL_EITEEN] = 0;
    mem[FEEL_RATCNT] = 1;
    mem[FEEL_UPDCNT] = 1;
    io[FEEL_IO_SLOPE] = FEEL_SLOPE_POSITIVE;
    io[FEEL_IO_CYCLE] = 0;
}

static void scope_command(int64_t *mem, int64_t *io)
{
    io[FEEL_IO_DA0] = da_word(0, scalcm(llss(mem[FEEL_COMRAT], 2)));
}

/* The position command both programs end their update with: EITEEN reset by the sign
 * switch, shifted by SHFTP, limited by LIMITC, written to D/A channel 2. */
static void position_command(int64_t *mem, int64_t *io, int64_t switches, int64_t shftp)
{
    if (is_negative(switches)) {
        mem[FEEL_EITEEN] = 0;
        mem[FEEL_COMPOS] = 0;
    }
    int64_t intco2 = lrss(mem[FEEL_COMPOS], shftp);
    mem[FEEL_INTCO2] = intco2;
    int64_t upcom = clamp_word(intco2, mem[FEEL_LIMITC]);
    mem[FEEL_UPCOM] = upcom;
    io[FEEL_IO_DA2] = da_word(2, scalcm(upcom));
}

static void update(int64_t *mem, int64_t *io, int64_t switches, int64_t force_shift,
                   int64_t shftp, int ones)
{
    int64_t intfor = tad(lrss(mem[FEEL_FORCE], force_shift), mem[FEEL_BIAS]);
    mem[FEEL_INTFOR] = intfor;
    io[FEEL_IO_DA3] = da_word(3, scalcm(intfor));

    int64_t count = tad(mem[FEEL_UPDCNT], WORD_MASK);
    mem[FEEL_UPDCNT] = count;
    if (count == 0) {
        mem[FEEL_UPDCNT] = to_word(mem[FEEL_UPDDLY]);
        if (outside_deadband(intfor, mem[FEEL_FEDBND], ones)) {
            int64_t rforce;
            intfor = soft_limit(intfor, mem[FEEL_FEDBND], mem[FEEL_LIMITF], &rforce);
            mem[FEEL_INTFOR] = intfor;
            mem[FEEL_RFORCE] = rforce;
        } else {
            mem[FEEL_RFORCE] = 0;
        }
        int64_t intrat = tad(mem[FEEL_COMRAT], negate(mem[FEEL_RFORCE]));
        mem[FEEL_INTRAT] = intrat;
        if (outside_deadband(intrat, mem[FEEL_DEDBND], ones)) {
            int64_t uprate;
            intrat = soft_limit(intrat, mem[FEEL_DEDBND], mem[FEEL_LIMITR], &uprate);
            mem[FEEL_INTRAT] = intrat;
            mem[FEEL_UPRATE] = uprate;
        } else {
            mem[FEEL_UPRATE] = 0;
        }
        int64_t eiteen = saturating_add(mem[FEEL_EITEEN], mem[FEEL_UPRATE]);
        mem[FEEL_EITEEN] = eiteen;
        mem[FEEL_COMPOS] = eiteen;
    }
    position_command(mem, io, switches, shftp);
}

/* The start of a cycle, the same in both programs: the first cycle's initialisation,
 * the slope's direction, the commanded rate stepped each RATDLY cycles, the scope.
 * Returns whether the slope is positive. */
static int cycle_start(int64_t *mem, int64_t *io)
{
    if (io[FEEL_IO_SLOPE] == FEEL_SLOPE_START)
        feel_start(mem, io);
    int positive = io[FEEL_IO_SLOPE] == FEEL_SLOPE_POSITIVE;
    int64_t count = tad(mem[FEEL_RATCNT], WORD_MASK);
    mem[FEEL_RATCNT] = count;
    if (count == 0) {
        if (positive)
            mem[FEEL_COMRAT] = tad(mem[FEEL_COMRAT], mem[FEEL_INC]);
        else
            mem[FEEL_COMRAT] = tad(mem[FEEL_COMRAT], negate(mem[FEEL_INC]));
        mem[FEEL_RATCNT] = to_word(mem[FEEL_RATDLY]);
    }
    scope_command(mem, io);
    return positive;
}

/* The end of a cycle, the same in both programs: the timing pulse on D/A channel 4,
 * the RELAY display of the switch-selected word, the slope's turn at APL, the count.
 * Returns the D/A channel 2 word. */
static int64_t cycle_end(int64_t *mem, int64_t *io, int64_t switches, int ones,
                         int positive)
{
    /* timing pulse on D/A channel 4 */
    int64_t amplitude = positive ? mem[FEEL_TIMER] : negate(mem[FEEL_TIMER]);
    io[FEEL_IO_DA4_PULSE] = da_word(4, scalcm(llss(amplitude, 2)));
    io[FEEL_IO_DA4] = da_word(4, scalcm(0));
    /* RELAY */
    int64_t address = tad(0, switches & RELAY_SELECT_MASK);
    mem[FEEL_ADREL] = address;
    int64_t value = address < FEEL_N_VARIABLES ? mem[address] : 0;
    io[FEEL_IO_RELAY] = sign_magnitude(value, ones);
    if (positive) {
        int64_t tinc = tad(mem[FEEL_COMRAT], mem[FEEL_INC]);
        mem[FEEL_TINC] = tinc;
        if (!is_negative(tad(tinc, negate(mem[FEEL_APL])))) {
            mem[FEEL_COMRAT] = to_word(mem[FEEL_APL]);
            scope_command(mem, io);
            mem[FEEL_VMAX] = mem[FEEL_COMRAT];
            io[FEEL_IO_SLOPE] = FEEL_SLOPE_NEGATIVE;
        }
    } else {
        int64_t tinc = tad(mem[FEEL_INC], negate(mem[FEEL_COMRAT]));
        mem[FEEL_TINC] = tinc;
        if (!is_negative(tad(tinc, negate(mem[FEEL_APL])))) {
            mem[FEEL_COMRAT] = negate(mem[FEEL_APL]);
            scope_command(mem, io);
            mem[FEEL_VMIN] = mem[FEEL_COMRAT];
            io[FEEL_IO_SLOPE] = FEEL_SLOPE_POSITIVE;
        }
    }
    io[FEEL_IO_CYCLE] += 1;
    return io[FEEL_IO_DA2];
}

int64_t feel_cycle(int64_t *mem, int64_t *io, int64_t adrb, int64_t switches,
                   int64_t force_shift, int64_t read_shift, int64_t shftp)
{
    const int ones = 1; /* the PDP-9 hardware GSM */
    int positive = cycle_start(mem, io);
    switches = to_word(switches);
    mem[FEEL_FORCE] = lrss(negate(to_word(adrb)), read_shift); /* READ */
    update(mem, io, switches, force_shift, shftp, ones);
    return cycle_end(mem, io, switches, ones, positive);
}

/* hydroservo.computer.interface.adc_reading: rounded, saturated; a NaN reads as 0. */
int64_t feel_adc_count(double force_lb, double lb_per_count, double offset_counts,
                       int64_t bits)
{
    double x = force_lb / lb_per_count + offset_counts + 0.5;
    int64_t top = (int64_t)1 << (bits - 1);
    if (x != x)
        return 0;
    if (x >= (double)top)
        return top - 1;
    if (x < (double)-top)
        return -top;
    return (int64_t)floor(x);
}

int64_t feel_adrb_word(int64_t count, int64_t read_shift)
{
    return (-(count * ((int64_t)1 << read_shift))) & WORD_MASK; /* count << read_shift, negated */
}

/* ------------------------------------------------------------------------ FEEL2
 * hydroservo.computer.feel2's cycle (FEEL's, with FG1, the force laws and the software
 * loops behind the bits of MODE), operation for operation. The safety layer is safety.c,
 * the update around the cycle with the faults engine.c's feel2_update. */

#define FEEL2_MAX 0377777LL

static int64_t magnitude(int64_t w)
{
    int64_t s = to_signed(w);
    return s < 0 ? -s : s;
}

static int64_t saturate(int64_t v)
{
    if (v > FEEL2_MAX)
        return FEEL2_MAX;
    if (v < -FEEL2_MAX)
        return to_word(-FEEL2_MAX);
    return to_word(v);
}

static int64_t sat_add(int64_t a, int64_t b) { return saturate(to_signed(a) + to_signed(b)); }

static int64_t shift_right(int64_t v, int64_t s)
{
    /* Python's >> of a non-negative integer: any count, 0 beyond the bits */
    return s >= 63 ? 0 : v >> s;
}

static int64_t mul_shift(int64_t x, int64_t m, int64_t s)
{
    int64_t p = shift_right(magnitude(x) * magnitude(m), s);
    if (is_negative(x) != is_negative(m))
        p = -p;
    return saturate(p);
}

static int64_t isqrt(int64_t n)
{
    int64_t root = 0, bit = (int64_t)1 << 34;
    while (bit > n)
        bit >>= 2;
    while (bit != 0) {
        if (n >= root + bit) {
            n -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    return root;
}

static int64_t floor_div(int64_t a, int64_t b)
{
    int64_t q = a / b;
    if ((a % b != 0) && ((a < 0) != (b < 0)))
        q -= 1;
    return q;
}

static int64_t force_law(int64_t x, int64_t law, int64_t ref)
{
    if (law == 0)
        return to_word(x);
    int64_t mag = magnitude(x);
    int64_t r = to_signed(ref);
    int64_t q = law == 1 ? floor_div(mag * mag, r) : isqrt(mag * r);
    if (is_negative(x))
        q = -q;
    return saturate(q);
}

static int64_t soft(int64_t x, int64_t deadband)
{
    return !is_negative(x) ? tad(x, negate(deadband)) : tad(x, deadband);
}

static int64_t read_word(int64_t adrb, int64_t read_shift)
{
    return lrss(negate(to_word(adrb)), read_shift);
}

static void software_loops(int64_t *mem, int64_t *ext, int64_t *io)
{
    int64_t cs = ext[FEEL2_CSHFT], g = ext[FEEL2_GUARD];
    int64_t err = tad(mem[FEEL_UPCOM], negate(ext[FEEL2_POS]));
    ext[FEEL2_PGW] = mul_shift(err, ext[FEEL2_PGM], ext[FEEL2_PGS]);
    int64_t tach_sum = saturate((to_signed(ext[FEEL2_TACH]) + to_signed(ext[FEEL2_TACHP]))
                                * ((int64_t)1 << g)); /* << g */
    int64_t ilg = sat_add(mul_shift(ext[FEEL2_ILGP], ext[FEEL2_KLA], cs),
                          mul_shift(tach_sum, ext[FEEL2_KLB], cs));
    int64_t ivg = sat_add(mul_shift(ext[FEEL2_IVG], ext[FEEL2_KVC], cs),
                          sat_add(mul_shift(ilg, ext[FEEL2_KVD0], cs),
                                  mul_shift(ext[FEEL2_ILGP], ext[FEEL2_KVD1], cs)));
    ext[FEEL2_ILG] = ilg;
    ext[FEEL2_IVG] = ivg;
    ext[FEEL2_ILGP] = ilg;
    ext[FEEL2_TACHP] = ext[FEEL2_TACH];
    int64_t valve = sat_add(ext[FEEL2_PGW], negate(lrss(ivg, g)));
    if (ext[FEEL2_MODE] & FEEL2_SW_FG1)
        valve = sat_add(valve, negate(ext[FEEL2_FG1W]));
    valve = clamp_word(valve, ext[FEEL2_LIMITV]);
    ext[FEEL2_VALVE] = valve;
    io[FEEL2_IO_DA5] = da_word(5, scalcm(valve));
}

static void update2(int64_t *mem, int64_t *ext, int64_t *io, int64_t switches,
                    int64_t force_shift, int64_t shftp, int ones)
{
    int64_t mode = ext[FEEL2_MODE];
    int64_t intfor = tad(lrss(mem[FEEL_FORCE], force_shift), mem[FEEL_BIAS]);
    mem[FEEL_INTFOR] = intfor;
    io[FEEL_IO_DA3] = da_word(3, scalcm(intfor));
    if (mode & FEEL2_SW_LAW) {
        intfor = tad(intfor, negate(ext[FEEL2_FSET]));
        mem[FEEL_INTFOR] = intfor;
    }
    int64_t count = tad(mem[FEEL_UPDCNT], WORD_MASK);
    mem[FEEL_UPDCNT] = count;
    if (count == 0) {
        mem[FEEL_UPDCNT] = to_word(mem[FEEL_UPDDLY]);
        if (outside_deadband(intfor, mem[FEEL_FEDBND], ones)) {
            intfor = soft(intfor, mem[FEEL_FEDBND]);
            mem[FEEL_INTFOR] = intfor;
            int64_t phi = (mode & FEEL2_SW_LAW) ? force_law(intfor, ext[FEEL2_LAWK],
                                                            ext[FEEL2_FREF]) : intfor;
            mem[FEEL_RFORCE] = clamp_word(phi, mem[FEEL_LIMITF]);
        } else {
            mem[FEEL_RFORCE] = 0;
        }
        int64_t intrat = tad(mem[FEEL_COMRAT], negate(mem[FEEL_RFORCE]));
        mem[FEEL_INTRAT] = intrat;
        if (outside_deadband(intrat, mem[FEEL_DEDBND], ones)) {
            intrat = soft(intrat, mem[FEEL_DEDBND]);
            mem[FEEL_INTRAT] = intrat;
            mem[FEEL_UPRATE] = clamp_word(intrat, mem[FEEL_LIMITR]);
        } else {
            mem[FEEL_UPRATE] = 0;
        }
        int64_t eiteen = saturating_add(mem[FEEL_EITEEN], mem[FEEL_UPRATE]);
        mem[FEEL_EITEEN] = eiteen;
        mem[FEEL_COMPOS] = eiteen;
    }
    position_command(mem, io, switches, shftp);
    if (mode & FEEL2_SW_FG1) {
        ext[FEEL2_FG1W] = mul_shift(mem[FEEL_FORCE], ext[FEEL2_FG1M], ext[FEEL2_FG1S]);
        if (!(mode & FEEL2_SW_LOOPS))
            io[FEEL2_IO_DA1] = da_word(1, scalcm(negate(ext[FEEL2_FG1W])));
    }
    if (mode & FEEL2_SW_LOOPS)
        software_loops(mem, ext, io);
}

int64_t feel2_cycle(int64_t *mem, int64_t *ext, int64_t *io, int64_t adrb, int64_t adrb_pos,
                    int64_t adrb_tach, int64_t switches, int64_t force_shift,
                    int64_t read_shift, int64_t shftp)
{
    const int ones = 1; /* the PDP-9 hardware GSM */
    int positive = cycle_start(mem, io);
    switches = to_word(switches);
    mem[FEEL_FORCE] = read_word(adrb, read_shift);
    if (ext[FEEL2_MODE] & FEEL2_SW_LOOPS) {
        ext[FEEL2_POS] = read_word(adrb_pos, 6);
        ext[FEEL2_TACH] = read_word(adrb_tach, 6);
    }
    update2(mem, ext, io, switches, force_shift, shftp, ones);
    return cycle_end(mem, io, switches, ones, positive);
}
