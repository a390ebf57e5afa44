/* plant.c - the physics of one control step, the static start and the neuron layer (see plant.h). */
#include "plant.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Accumulator lanes of the bolus's per-ring force sums: the Rust plant's `LANES`, so they round alike. */
#define LANES 4

cref_scene cref_default_scene(void) {
    cref_scene s;
    s.rings = 20;
    s.particles_per_ring = 24;
    s.length = 8.0;
    s.radius = 1.0;
    s.thickness = 0.4;
    s.particle_mass = 1.0;
    s.k_s = 100.0;
    s.bolus_diameter = 2.5;
    s.bolus_mass = 12.0;
    s.bolus_z0 = ((double)(s.rings / 2) + 0.5) * s.length / (double)s.rings;
    s.k_n = 1000.0;
    s.gamma_n = 1.0;
    s.f_c = 20.0;
    s.dt = 0.025;
    s.steps = 400;
    s.sensor_threshold = 0.05;
    return s;
}

static inline int64_t order_bits(double value);

/* Magnitude of the elastic Hertz force at overlap `delta`. */
static double elastic_force(const cref_plant *p, double delta) {
    return delta <= 0.0 ? 0.0 : p->elastic * delta * sqrt(delta);
}

/* The balance point x = b + s (a - b) of one particle on the ray from the bolus centre through its
 * tether point: the root of F_hertz(r_sum - s r0) = k_s (s - 1) r0, by bracketed Newton. */
static double solve_ray(const cref_plant *p, double r0) {
    const double k_s = p->scene.k_s;
    double lo = 1.0, hi = p->r_sum / r0;
    double s = 0.5 * (lo + hi);
    for (int iteration = 0; iteration < 200; iteration++) {
        double gs = elastic_force(p, p->r_sum - s * r0) - k_s * (s - 1.0) * r0;
        if (gs > 0.0) {
            lo = s;
        } else {
            hi = s;
        }
        double delta = p->r_sum - s * r0;
        if (!(delta > 0.0)) {
            delta = 0.0;
        }
        double slope = -1.5 * p->elastic * sqrt(delta) * r0 - k_s * r0;
        double newton = s - gs / slope;
        double next = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
        if (next == s || hi - lo <= 4.0 * DBL_EPSILON * hi) {
            return next;
        }
        s = next;
    }
    return s;
}

/* Per ring the largest squared tether offset, and the axial bound, from the tether forces now
 * (used once, at the start; the step's pass keeps them itself). */
static void measure_offsets(const cref_plant *p, cref_state *st) {
    const int n = p->scene.particles_per_ring;
    const double inverse_sq = (1.0 + 1e-12) / (p->scene.k_s * p->scene.k_s);
    double axial = 0.0;
    for (int k = 0; k < p->scene.rings; k++) {
        double widest = 0.0;
        for (int i = k * n; i < (k + 1) * n; i++) {
            double sq = st->fx[i] * st->fx[i] + st->fy[i] * st->fy[i] + st->fz[i] * st->fz[i];
            widest = sq > widest ? sq : widest;
            double zz = st->fz[i] * st->fz[i];
            axial = zz > axial ? zz : axial;
        }
        st->ring_offset_sq[k] = widest * inverse_sq;
    }
    st->max_axial_offset = sqrt(axial * inverse_sq) * (1.0 + 1e-12);
}

/* f_c spread over each ring of `bits`, towards the axis from each particle; `sign` -1 takes it off. */
static void add_contraction(const cref_plant *p, cref_state *st, uint32_t bits, double sign) {
    const int n = p->scene.particles_per_ring;
    const double per_particle = sign * p->scene.f_c / (double)n;
    for (int k = 0; k < p->scene.rings; k++) {
        if (!((bits >> k) & 1u)) {
            continue;
        }
        double *restrict fx = st->fx + k * n, *restrict fy = st->fy + k * n;
        const double *restrict x = st->x + k * n, *restrict y = st->y + k * n;
        for (int j = 0; j < n; j++) {
            /* Computed unconditionally, then selected: a select vectorizes, a guarded division not. */
            const double rho = sqrt(x[j] * x[j] + y[j] * y[j]);
            const double ratio = per_particle / rho;
            const double s = rho > 0.0 ? ratio : 0.0;
            fx[j] -= s * x[j];
            fy[j] -= s * y[j];
        }
    }
}

/* -(sum of `values`) over n elements in LANES lanes (the remainder in lane 0), lane 0 added first:
 * the rounding of the Rust plant's ring sums. */
static inline double lane_negated_sum(const double *values, int n) {
    double lanes[LANES] = {0.0, 0.0, 0.0, 0.0};
    const int blocked = n - n % LANES;
    for (int j0 = 0; j0 < blocked; j0 += LANES) {
        for (int l = 0; l < LANES; l++) {
            lanes[l] -= values[j0 + l];
        }
    }
    for (int j = blocked; j < n; j++) {
        lanes[0] -= values[j];
    }
    return ((lanes[0] + lanes[1]) + lanes[2]) + lanes[3];
}

/* Hertz contact of the bolus with the particles of ring `ring` (seen shifted by `image` along z),
 * added to the membrane's forces; the opposite, summed ring by ring, added to `fb`. One branch-free
 * loop (it vectorizes, square root and division included), then the bolus's lane sums. */
static inline void contact_ring(const cref_plant *p, cref_state *restrict st, int ring, double image,
                                double fb[3]) {
    const int n = p->scene.particles_per_ring;
    const int start = ring * n;
    const double r_sum = p->r_sum, r_sum_sq = p->r_sum * p->r_sum, r_eff = p->r_eff;
    const double k_n = p->scene.k_n, damping = p->damping;
    const double bx = st->bolus_x[0], by = st->bolus_x[1], bz = st->bolus_x[2];
    const double bvx = st->bolus_v[0], bvy = st->bolus_v[1], bvz = st->bolus_v[2];
    for (int j = 0; j < n; j++) {
        const int i = start + j;
        const double dx = st->x[i] - bx, dy = st->y[i] - by, dz = (st->z[i] + image) - bz;
        const double r2 = dx * dx + dy * dy + dz * dz;
        const double dv_dot_d = (st->vx[i] - bvx) * dx + (st->vy[i] - bvy) * dy + (st->vz[i] - bvz) * dz;
        /* Both sides computed, then selected (no branch: the loop vectorizes). */
        const int touching = (r2 < r_sum_sq) & (r2 > 0.0);
        const double root = sqrt(r2);
        const double r = touching ? root : r_sum;
        /* One division per pair, as LAMMPS's gran/hertz/history does. */
        const double inv_r = 1.0 / r;
        const double delta = r_sum - r;
        double normal = k_n * delta * inv_r;
        normal -= damping * dv_dot_d * (inv_r * inv_r);
        const double force = sqrt(delta * r_eff) * normal;
        const double s = touching ? force : 0.0;
        const double gx = s * dx, gy = s * dy, gz = s * dz;
        st->fx[i] += gx;
        st->fy[i] += gy;
        st->fz[i] += gz;
        st->pair_x[j] = gx;
        st->pair_y[j] = gy;
        st->pair_z[j] = gz;
    }
    fb[0] += lane_negated_sum(st->pair_x, n);
    fb[1] += lane_negated_sum(st->pair_y, n);
    fb[2] += lane_negated_sum(st->pair_z, n);
}

/* Euclidean quotient of a by b (b > 0). */
static long floor_div(long a, long b) {
    long q = a / b;
    return (a % b < 0) ? q - 1 : q;
}

/* Contact over the rings the bolus can reach, each through its periodic image nearest the bolus, in
 * axial order; a ring that provably cannot touch the bolus (its offset bound) is skipped. */
static void add_contact(const cref_plant *p, cref_state *st) {
    const int rings = p->scene.rings;
    const double spacing = p->spacing, length = p->scene.length;
    const double reach = p->r_sum + st->max_axial_offset;
    const double bz = st->bolus_x[2];
    double fb[3] = {0.0, 0.0, 0.0};
    if (isfinite(bz) && isfinite(reach)) {
        double lo = ceil((bz - reach) / spacing - 0.5), hi = floor((bz + reach) / spacing - 0.5);
        long first = (long)lo, last = (long)hi;
        if (hi - lo + 1.0 >= (double)rings) {
            first = (long)ceil((bz - 0.5 * length) / spacing - 0.5);
            last = first + rings - 1;
        }
        const double bolus_radial = sqrt(st->bolus_x[0] * st->bolus_x[0] + st->bolus_x[1] * st->bolus_x[1]);
        const double limit = p->r_sum * p->r_sum * (1.0 + 1e-9);
        for (long unwrapped = first; unwrapped <= last; unwrapped++) {
            long q = floor_div(unwrapped, rings);
            int ring = (int)(unwrapped - q * rings);
            double centre = ((double)unwrapped + 0.5) * spacing;
            double radial_gap = p->scene.radius - sqrt(st->ring_offset_sq[ring]) - bolus_radial;
            double axial_gap = fabs(centre - bz) - st->max_axial_offset;
            radial_gap = radial_gap > 0.0 ? radial_gap : 0.0;
            axial_gap = axial_gap > 0.0 ? axial_gap : 0.0;
            if (radial_gap * radial_gap + axial_gap * axial_gap > limit) {
                continue;
            }
#ifdef CREF_SKIP_RESTING
            st->awake |= 1u << ring;
#endif
            contact_ring(p, st, ring, (double)q * length, fb);
        }
    }
    for (int a = 0; a < 3; a++) {
        st->bolus_f[a] = 0.0 + fb[a];
    }
}

int cref_init(cref_plant *p, cref_state *st, const cref_scene *scene, char *error, size_t error_len) {
    const int rings = scene->rings, n = scene->particles_per_ring;
    if (rings < 5 || rings > CREF_MAX_RINGS || n < 1 || n > CREF_MAX_PER_RING) {
        snprintf(error, error_len, "rings must be in 5..=%d and particles_per_ring in 1..=%d", CREF_MAX_RINGS,
                 CREF_MAX_PER_RING);
        return -1;
    }
    if (!(scene->k_n > 0.0 && scene->gamma_n > 0.0 && scene->f_c > 0.0)) {
        snprintf(error, error_len, "k_n, gamma_n and f_c must be > 0 (the default episode's terms)");
        return -1;
    }
    memset(p, 0, sizeof *p);
    memset(st, 0, sizeof *st);
    p->scene = *scene;
    p->particles = rings * n;
    p->spacing = scene->length / (double)rings;
    const double r_bolus = 0.5 * scene->bolus_diameter, r_particle = 0.5 * scene->thickness;
    p->r_eff = r_bolus * r_particle / (r_bolus + r_particle);
    p->r_sum = r_bolus + r_particle;
    p->elastic = scene->k_n * sqrt(p->r_eff);
    p->damping = scene->bolus_mass * scene->particle_mass / (scene->bolus_mass + scene->particle_mass) *
                 scene->gamma_n;
    const double pi = 3.14159265358979323846;
    for (int k = 0; k < rings; k++) {
        const double z = ((double)k + 0.5) * p->spacing;
        for (int j = 0; j < n; j++) {
            const double phi = 2.0 * pi * (double)j / (double)n;
            p->ax[k * n + j] = scene->radius * cos(phi);
            p->ay[k * n + j] = scene->radius * sin(phi);
            p->az[k * n + j] = z;
        }
    }
    /* The static start: each particle balances spring against contact on its own ray. */
    st->bolus_x[2] = scene->bolus_z0;
    for (int i = 0; i < p->particles; i++) {
        double dx = p->ax[i] - st->bolus_x[0], dy = p->ay[i] - st->bolus_x[1], dz = p->az[i] - st->bolus_x[2];
        dz -= scene->length * round(dz / scene->length);
        const double r0 = sqrt(dx * dx + dy * dy + dz * dz);
        st->x[i] = p->ax[i];
        st->y[i] = p->ay[i];
        st->z[i] = p->az[i];
        if (r0 >= p->r_sum) {
            continue;
        }
        if (r0 == 0.0) {
            snprintf(error, error_len, "a tether point sits at the bolus centre; move bolus_z0");
            return -1;
        }
        const double s = solve_ray(p, r0);
        st->x[i] = p->ax[i] + dx * (s - 1.0);
        st->y[i] = p->ay[i] + dy * (s - 1.0);
        st->z[i] = p->az[i] + dz * (s - 1.0);
    }
    for (int i = 0; i < p->particles; i++) {
        st->fx[i] = (p->ax[i] - st->x[i]) * scene->k_s;
        st->fy[i] = (p->ay[i] - st->y[i]) * scene->k_s;
        st->fz[i] = (p->az[i] - st->z[i]) * scene->k_s;
    }
    st->awake = rings >= 32 ? 0xffffffffu : ((1u << rings) - 1u);
    measure_offsets(p, st);
    add_contact(p, st);
#ifdef CREF_SKIP_RESTING
    /* The rings exactly at rest: every particle on its tether point (and not -0.0, which the drift
     * would turn into +0.0), velocity and force +0.0. */
    for (int k = 0; k < rings; k++) {
        int rest = 1;
        for (int i = k * n; i < (k + 1) * n && rest; i++) {
            const double c[3] = {st->x[i], st->y[i], st->z[i]}, a[3] = {p->ax[i], p->ay[i], p->az[i]};
            const double v[3] = {st->vx[i], st->vy[i], st->vz[i]}, f[3] = {st->fx[i], st->fy[i], st->fz[i]};
            for (int d = 0; d < 3; d++) {
                rest &= order_bits(c[d]) == order_bits(a[d]) && order_bits(c[d] + 0.0) == order_bits(c[d]) &&
                        order_bits(v[d]) == 0 && order_bits(f[d]) == 0;
            }
        }
        if (rest) {
            st->awake &= ~(1u << k);
        }
    }
#endif
    return 0;
}

/* The bits of a value >= +0 as a signed 64-bit integer: they order as the values do, and an integer
 * maximum vectorizes (a floating-point one, with its NaN and signed-zero rules, does not without
 * -ffast-math). Exact: the maximum found is one of the values. */
static inline int64_t order_bits(double value) {
    int64_t bits;
    memcpy(&bits, &value, sizeof bits);
    return bits;
}

static inline double from_bits(int64_t bits) {
    double value;
    memcpy(&value, &bits, sizeof value);
    return value;
}

/* The fused pass over the membrane, ring by ring: the pending and the first half-kick, the drift, the
 * tether force at the new position, and the ring's largest squared tether force and axial force (the
 * offset bounds of sensing and contact). `pending` is a constant at each call, so each variant is one
 * loop without branches. Returns the largest squared axial tether force. */
static inline double membrane_pass(const cref_plant *restrict p, cref_state *restrict st, const int pending,
                                   double c, double h) {
    const double k_s = p->scene.k_s;
    const double inverse_sq = (1.0 + 1e-12) / (k_s * k_s);
    const int n = p->scene.particles_per_ring;
    int64_t axial = 0;
    for (int k = 0; k < p->scene.rings; k++) {
#ifdef CREF_SKIP_RESTING
        if (!((st->awake >> k) & 1u)) {
            continue;
        }
#endif
        int64_t widest = 0;
        for (int i = k * n; i < (k + 1) * n; i++) {
            double vxi = st->vx[i], vyi = st->vy[i], vzi = st->vz[i];
            if (pending) {
                vxi += st->fx[i] * c;
                vyi += st->fy[i] * c;
                vzi += st->fz[i] * c;
            }
            vxi += st->fx[i] * c;
            vyi += st->fy[i] * c;
            vzi += st->fz[i] * c;
            st->vx[i] = vxi;
            st->vy[i] = vyi;
            st->vz[i] = vzi;
            const double xi = st->x[i] + vxi * h, yi = st->y[i] + vyi * h, zi = st->z[i] + vzi * h;
            st->x[i] = xi;
            st->y[i] = yi;
            st->z[i] = zi;
            const double gx = (p->ax[i] - xi) * k_s, gy = (p->ay[i] - yi) * k_s, gz = (p->az[i] - zi) * k_s;
            st->fx[i] = gx;
            st->fy[i] = gy;
            st->fz[i] = gz;
            const int64_t sq = order_bits(gx * gx + gy * gy + gz * gz), zz = order_bits(gz * gz);
            widest = sq > widest ? sq : widest;
            axial = zz > axial ? zz : axial;
        }
        st->ring_offset_sq[k] = from_bits(widest) * inverse_sq;
    }
    return from_bits(axial);
}

/* The pending second half-kick, now (before the contraction changes under it). */
static void finish_kick(const cref_plant *p, cref_state *st) {
    if (!st->kick_pending) {
        return;
    }
    const double h = p->scene.dt;
    const double c = 0.5 * h / p->scene.particle_mass;
    for (int i = 0; i < p->particles; i++) {
        st->vx[i] += st->fx[i] * c;
    }
    for (int i = 0; i < p->particles; i++) {
        st->vy[i] += st->fy[i] * c;
    }
    for (int i = 0; i < p->particles; i++) {
        st->vz[i] += st->fz[i] * c;
    }
    const double cb = 0.5 * h / p->scene.bolus_mass;
    for (int a = 0; a < 3; a++) {
        st->bolus_v[a] += st->bolus_f[a] * cb;
    }
    st->kick_pending = 0;
}

void cref_step(const cref_plant *p, cref_state *st, uint32_t word) {
    const int rings = p->scene.rings;
    word &= rings >= 32 ? 0xffffffffu : ((1u << rings) - 1u);
    /* Zero-order hold: at a change only the contraction forces change, at the current positions. */
    if (word != st->contracting) {
        finish_kick(p, st);
        const uint32_t on = word & ~st->contracting, off = st->contracting & ~word;
        st->contracting = word;
#ifdef CREF_SKIP_RESTING
        st->awake |= on;
#endif
        if (on) {
            add_contraction(p, st, on, 1.0);
        }
        if (off) {
            add_contraction(p, st, off, -1.0);
        }
    }
    /* Velocity Verlet, one substep of dt: the fused membrane pass, the offset bounds, the bolus, then
     * the forces at the new positions (contraction of the held rings, contact). */
    const double h = p->scene.dt;
    const double c = 0.5 * h / p->scene.particle_mass;
    const double axial = st->kick_pending ? membrane_pass(p, st, 1, c, h) : membrane_pass(p, st, 0, c, h);
    const double inverse_sq = (1.0 + 1e-12) / (p->scene.k_s * p->scene.k_s);
    st->max_axial_offset = sqrt(axial * inverse_sq) * (1.0 + 1e-12);
    const double cb = 0.5 * h / p->scene.bolus_mass;
    for (int a = 0; a < 3; a++) {
        if (st->kick_pending) {
            st->bolus_v[a] += st->bolus_f[a] * cb;
        }
        st->bolus_v[a] += st->bolus_f[a] * cb;
        st->bolus_x[a] += st->bolus_v[a] * h;
    }
    st->kick_pending = 1;
    if (word) {
        add_contraction(p, st, word, 1.0);
    }
    add_contact(p, st);
}

/* Mean outward radial displacement of ring `k`, summed in particle order (from -0.0). */
static double mean_radial_displacement(const cref_plant *p, const cref_state *st, int k) {
    const int n = p->scene.particles_per_ring;
    const double *x = st->x + k * n, *y = st->y + k * n;
    double radial[CREF_MAX_PER_RING];
    for (int j = 0; j < n; j++) {
        radial[j] = sqrt(x[j] * x[j] + y[j] * y[j]) - p->scene.radius;
    }
    double sum = -0.0;
    for (int j = 0; j < n; j++) {
        sum += radial[j];
    }
    return sum / (double)n;
}

int cref_sense(const cref_plant *p, const cref_state *st) {
    const double threshold = p->scene.sensor_threshold;
    const double may_fire = threshold * threshold;
    /* A ring's mean displacement is at most its largest tether offset: measure only rings that can
     * fire, and of those only the ones that can beat the ring with the widest bound. */
    int widest = -1;
    double widest_sq = 0.0;
    for (int k = 0; k < p->scene.rings; k++) {
        const double o = st->ring_offset_sq[k];
        if (o > may_fire && (widest < 0 || !(widest_sq >= o))) {
            widest = k;
            widest_sq = o;
        }
    }
    if (widest < 0) {
        return -1;
    }
    const double to_beat = mean_radial_displacement(p, st, widest);
    int best = -1;
    double best_d = 0.0;
    for (int k = 0; k < p->scene.rings; k++) {
        const double o = st->ring_offset_sq[k];
        double d = 0.0;
        if (k == widest) {
            d = to_beat;
        } else if (o > may_fire && sqrt(o) + 1e-9 >= to_beat) {
            d = mean_radial_displacement(p, st, k);
        }
        if (d > threshold && (best < 0 || d > best_d)) {
            best = k;
            best_d = d;
        }
    }
    return best;
}

uint32_t cref_actuate(uint32_t window, int ring, int rings) {
    uint32_t word = 0;
    if (ring < 0 || ring >= rings) {
        return 0;
    }
    for (int d = 0; d < 5; d++) {
        if ((window >> d) & 1u) {
            word |= 1u << ((ring + d + 2 * rings - 2) % rings);
        }
    }
    return word;
}

void cref_copy(const cref_plant *p, cref_state *to, const cref_state *from) {
    const size_t bytes = (size_t)p->particles * sizeof(double);
    memcpy(to->x, from->x, bytes);
    memcpy(to->y, from->y, bytes);
    memcpy(to->z, from->z, bytes);
    memcpy(to->vx, from->vx, bytes);
    memcpy(to->vy, from->vy, bytes);
    memcpy(to->vz, from->vz, bytes);
    memcpy(to->fx, from->fx, bytes);
    memcpy(to->fy, from->fy, bytes);
    memcpy(to->fz, from->fz, bytes);
    memcpy(to->bolus_x, from->bolus_x, sizeof to->bolus_x);
    memcpy(to->bolus_v, from->bolus_v, sizeof to->bolus_v);
    memcpy(to->bolus_f, from->bolus_f, sizeof to->bolus_f);
    memcpy(to->ring_offset_sq, from->ring_offset_sq, sizeof to->ring_offset_sq);
    to->max_axial_offset = from->max_axial_offset;
    to->contracting = from->contracting;
    to->kick_pending = from->kick_pending;
    to->awake = from->awake;
}
