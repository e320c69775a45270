/* FEEL on 18-bit words (feel.c): the memory layout and I/O slots of
 * hydroservo.computer.feel, the same indices. */
#ifndef HYDROSERVO_FEEL_H
#define HYDROSERVO_FEEL_H

#include <stdint.h>

enum {
    FEEL_COMRAT, FEEL_INTRAT, FEEL_UPRATE, FEEL_UPCOM, FEEL_INTCO2, FEEL_EITEEN, FEEL_COMPOS,
    FEEL_FORCE, FEEL_RFORCE, FEEL_INTFOR, FEEL_CHAN, FEEL_APL, FEEL_INC, FEEL_CNT, FEEL_TIMER,
    FEEL_VMAX, FEEL_VMIN, FEEL_TINC, FEEL_BIAS, FEEL_ADREL, FEEL_RATCNT, FEEL_RATDLY,
    FEEL_UPDCNT, FEEL_UPDDLY, FEEL_LIMITR, FEEL_LIMITF, FEEL_LIMITC, FEEL_DEDBND, FEEL_FEDBND,
    FEEL_N_VARIABLES
};

enum {
    FEEL_IO_DA0, FEEL_IO_DA2, FEEL_IO_DA3, FEEL_IO_DA4, FEEL_IO_DA4_PULSE, FEEL_IO_RELAY,
    FEEL_IO_SLOPE, FEEL_IO_CYCLE, FEEL_IO_SIZE
};

/* FEEL2's table (hydroservo.computer.feel2.EXT_NAMES) and its two D/A words after FEEL's */
enum {
    FEEL2_MODE, FEEL2_FSET, FEEL2_LAWK, FEEL2_FREF, FEEL2_FG1M, FEEL2_FG1S, FEEL2_PGM,
    FEEL2_PGS, FEEL2_LIMITV, FEEL2_KLA, FEEL2_KLB, FEEL2_KVC, FEEL2_KVD0, FEEL2_KVD1,
    FEEL2_CSHFT, FEEL2_GUARD, FEEL2_POS, FEEL2_TACH, FEEL2_TACHP, FEEL2_ILG, FEEL2_ILGP,
    FEEL2_IVG, FEEL2_FG1W, FEEL2_PGW, FEEL2_VALVE, FEEL2_N_EXT
};
#define FEEL2_IO_DA1 FEEL_IO_SIZE
#define FEEL2_IO_DA5 (FEEL_IO_SIZE + 1)
#define FEEL2_IO_SIZE (FEEL_IO_SIZE + 2)
#define FEEL2_SW_FG1 1
#define FEEL2_SW_LAW 2
#define FEEL2_SW_LOOPS 4

#define FEEL_SLOPE_START 0
#define FEEL_SLOPE_POSITIVE 1
#define FEEL_SLOPE_NEGATIVE (-1)

void feel_start(int64_t *mem, int64_t *io);
int64_t feel_cycle(int64_t *mem, int64_t *io, int64_t adrb, int64_t switches,
                   int64_t force_shift, int64_t read_shift, int64_t shftp);
int64_t feel2_cycle(int64_t *mem, int64_t *ext, int64_t *io, int64_t adrb, int64_t adrb_pos,
                    int64_t adrb_tach, int64_t switches, int64_t force_shift,
                    int64_t read_shift, int64_t shftp);
int64_t feel_da_count(int64_t field);
int64_t feel_adc_count(double force_lb, double lb_per_count, double offset_counts,
                       int64_t bits);
int64_t feel_adrb_word(int64_t count, int64_t read_shift);

#endif
