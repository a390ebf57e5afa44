/* plant.h - the oesophagus plant of MODEL.md in C99, for the default scene: the reference the Rust
 * plant's speed is measured against (scripts/bench-c.sh).
 *
 * Structure of arrays, one force evaluation per step, the kick/drift/tether/contraction work fused into
 * one pass over the membrane, contact only for the rings the bolus can reach. Every floating-point
 * operation is the one the Rust plant does, in its order (no fused multiply-add), so the two agree
 * bit for bit; see README.md beside this file. */
#ifndef CREF_PLANT_H
#define CREF_PLANT_H

#include <stddef.h>
#include <stdint.h>

/* The largest tube this program holds: the bus's 32 rings, 64 particles a ring. */
#define CREF_MAX_RINGS 32
#define CREF_MAX_PER_RING 64
#define CREF_MAX_PARTICLES (CREF_MAX_RINGS * CREF_MAX_PER_RING)

/* MODEL.md's table, reduced units. */
typedef struct {
    int rings;
    int particles_per_ring;
    double length, radius, thickness, particle_mass, k_s;
    double bolus_diameter, bolus_mass, bolus_z0;
    double k_n, gamma_n, f_c, dt;
    int steps;
    double sensor_threshold;
} cref_scene;

/* The paper's scene, the bolus at rest on the centre of ring N/2 (the Rust `Scene::default()`). */
cref_scene cref_default_scene(void);

/* What changes during an episode. Membrane columns are indexed ring * n + j. */
typedef struct {
    double x[CREF_MAX_PARTICLES], y[CREF_MAX_PARTICLES], z[CREF_MAX_PARTICLES];
    double vx[CREF_MAX_PARTICLES], vy[CREF_MAX_PARTICLES], vz[CREF_MAX_PARTICLES];
    /* All forces at the current positions: tether, contraction, contact. */
    double fx[CREF_MAX_PARTICLES], fy[CREF_MAX_PARTICLES], fz[CREF_MAX_PARTICLES];
    double bolus_x[3], bolus_v[3], bolus_f[3];
    /* Per ring, a bound on the largest squared offset of a particle from its tether point. */
    double ring_offset_sq[CREF_MAX_RINGS];
    /* A bound on every particle's |z - z_anchor|: widens the contact search to stay exact. */
    double max_axial_offset;
    /* Bit k: ring k contracts (the held actuator word). */
    uint32_t contracting;
    /* The last step's second half-kick is not yet applied to the velocities. */
    int kick_pending;
    /* Bit k: ring k is moved by the membrane pass. Built with CREF_SKIP_RESTING, the rings exactly at
     * rest (tether point, velocity and force +0.0: a fixed point of the step, bit for bit) are left
     * out until they contract or contact reaches them, as the Rust plant does; otherwise every ring. */
    uint32_t awake;
    /* Scratch, not part of the state (cref_copy leaves it out): one ring's contact pair forces. */
    double pair_x[CREF_MAX_PER_RING], pair_y[CREF_MAX_PER_RING], pair_z[CREF_MAX_PER_RING];
} cref_state;

/* The fixed parts: scene, tether points, derived constants. */
typedef struct {
    cref_scene scene;
    int particles;
    double ax[CREF_MAX_PARTICLES], ay[CREF_MAX_PARTICLES], az[CREF_MAX_PARTICLES];
    double spacing;
    /* Hertz pair constants: r_bolus + r_particle, R_eff, k_n sqrt(R_eff), m_eff gamma_n. */
    double r_sum, r_eff, elastic, damping;
} cref_plant;

/* Sets up `plant` for `scene` and writes the static start (the tube relaxed round the bolus held at
 * rest) to `start`. Returns 0, or -1 with a message in `error` for a scene this program cannot run. */
int cref_init(cref_plant *plant, cref_state *start, const cref_scene *scene, char *error, size_t error_len);

/* Copies the state of `from`'s particles (not the scratch) to `to`. */
void cref_copy(const cref_plant *plant, cref_state *to, const cref_state *from);

/* The firing ring now (the largest mean outward radial displacement above the threshold), or -1. */
int cref_sense(const cref_plant *plant, const cref_state *state);

/* One control step with the rings of `word` contracting throughout (zero-order hold). */
void cref_step(const cref_plant *plant, cref_state *state, uint32_t word);

/* The actuator word of window `window` (bit d: ring i - 2 + d) round firing ring `ring` (0 for -1). */
uint32_t cref_actuate(uint32_t window, int ring, int rings);

#endif
