/*
 * insnprofile.c - the instruction counter of insncount.c (same arguments, same "insncount:" log
 * lines, so `peristalsis pil` takes it as its plugin: PERISTALSIS_QEMU_PLUGIN=.../insnprofile.so)
 * that also counts, per guest address, the instructions executed inside the marker windows. At
 * exit it writes "ADDR COUNT" lines (ADDR in hex, Thumb bit clear) to $INSN_PROFILE (default
 * insnprofile.txt in QEMU's working directory). scripts/firmware-profile.sh runs it on a PIL run
 * and sums the counts by function (llvm-symbolizer-16). Slower than insncount.c: a callback per
 * instruction. Built by scripts/firmware-setup.sh next to insncount.so.
 */
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* From QEMU 7.2 include/qemu/qemu-plugin.h (QEMU_PLUGIN_VERSION 1). */
typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
extern void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t, qemu_plugin_vcpu_tb_trans_cb_t);
extern void qemu_plugin_register_atexit_cb(qemu_plugin_id_t, qemu_plugin_udata_cb_t, void *);
extern size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *);
extern struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *, size_t);
extern uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *);
extern void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *, enum qemu_plugin_op, void *, uint64_t);
extern void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *, enum qemu_plugin_op, void *, uint64_t);
extern void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *, qemu_plugin_vcpu_udata_cb_t,
                                                   enum qemu_plugin_cb_flags, void *);
extern void qemu_plugin_outs(const char *);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

/* Guest addresses seen, open addressing (a firmware has a few thousand instructions). */
#define SLOTS (1u << 16)
static struct slot { uint64_t pc, count; int used; } slots[SLOTS];

static struct {
    uint64_t mark_start, mark_stop;
    uint64_t in_window;            /* instructions executed in the open window */
    int open, verbose;
    uint64_t n, sum, min, max, total;
} st = { .mark_start = UINT64_MAX, .mark_stop = UINT64_MAX, .min = UINT64_MAX };

static struct slot *slot_of(uint64_t pc)
{
    uint32_t h = (uint32_t)(pc >> 1) * 2654435761u;
    for (uint32_t i = 0; i < SLOTS; i++) {
        struct slot *s = &slots[(h + i) & (SLOTS - 1)];
        if (!s->used) { s->used = 1; s->pc = pc; return s; }
        if (s->pc == pc) return s;
    }
    return NULL;
}

static void on_exec(unsigned int vcpu, void *udata)
{
    (void)vcpu;
    struct slot *s = udata;
    st.total++;
    if (s->pc == st.mark_start) { st.open = 1; st.in_window = 0; }
    if (s->pc == st.mark_stop && st.open) {
        st.open = 0;
        if (st.verbose) {
            char line[80];
            snprintf(line, sizeof line, "insncount: window %" PRIu64 " %" PRIu64 "\n", st.n, st.in_window);
            qemu_plugin_outs(line);
        }
        st.n++;
        st.sum += st.in_window;
        if (st.in_window < st.min) st.min = st.in_window;
        if (st.in_window > st.max) st.max = st.in_window;
    }
    if (st.open) { st.in_window++; s->count++; }
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        struct slot *s = slot_of(qemu_plugin_insn_vaddr(insn));
        if (s)
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_exec, QEMU_PLUGIN_CB_NO_REGS, s);
    }
}

static void at_exit_report(qemu_plugin_id_t id, void *udata)
{
    (void)id; (void)udata;
    char line[160];
    snprintf(line, sizeof line, "insncount: total %" PRIu64 "\n", st.total);
    qemu_plugin_outs(line);
    snprintf(line, sizeof line, "insncount: windows %" PRIu64 " sum %" PRIu64 " min %" PRIu64 " max %" PRIu64 "\n",
             st.n, st.sum, st.n ? st.min : 0, st.max);
    qemu_plugin_outs(line);
    const char *path = getenv("INSN_PROFILE");
    FILE *f = fopen(path && *path ? path : "insnprofile.txt", "w");
    if (!f)
        return;
    fprintf(f, "# windows %" PRIu64 "\n", st.n);
    for (uint32_t i = 0; i < SLOTS; i++)
        if (slots[i].used && slots[i].count)
            fprintf(f, "%" PRIx64 " %" PRIu64 "\n", slots[i].pc, slots[i].count);
    fclose(f);
}

__attribute__((visibility("default")))
int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv)
{
    (void)info;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strncmp(a, "start=", 6) == 0)
            st.mark_start = strtoull(a + 6, NULL, 0) & ~(uint64_t)1;
        else if (strncmp(a, "stop=", 5) == 0)
            st.mark_stop = strtoull(a + 5, NULL, 0) & ~(uint64_t)1;
        else if (strcmp(a, "verbose=on") == 0)
            st.verbose = 1;
        else {
            fprintf(stderr, "insnprofile: unknown argument '%s' (start=ADDR stop=ADDR verbose=on)\n", a);
            return -1;
        }
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
    qemu_plugin_register_atexit_cb(id, at_exit_report, NULL);
    return 0;
}
