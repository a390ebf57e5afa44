/*
 * insncount.c - QEMU TCG plugin (plugin API version 1, QEMU 7.2) that counts executed guest
 * instructions between two marker addresses, for `peristalsis pil` (hil/src/pil.rs).
 *
 *   qemu-system-arm ... -plugin insncount.so,start=ADDR,stop=ADDR[,verbose=on] -d plugin -D LOG
 *
 * start/stop: addresses of the first instruction of the firmware's insn_mark_start and
 * insn_mark_stop functions (hil/firmware/src/lib.rs), Thumb bit ignored. A window opens when
 * the start instruction executes and closes when the stop instruction executes; its count is
 * every instruction executed in between (start inclusive, stop exclusive). With verbose=on each
 * window is printed as it closes: "insncount: window INDEX COUNT". At exit:
 * "insncount: total N" and "insncount: windows N sum S min A max B".
 * One vCPU (Cortex-M). Built by scripts/firmware-setup.sh; needs only a C compiler, since the
 * few declarations of <qemu-plugin.h> it uses are repeated below.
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

static struct {
    uint64_t executed;             /* instructions executed so far */
    uint64_t mark_start, mark_stop;
    uint64_t opened_at;            /* `executed` when the open window started */
    int open, verbose;
    uint64_t n, sum, min, max;     /* closed windows */
} st = { .mark_start = UINT64_MAX, .mark_stop = UINT64_MAX, .min = UINT64_MAX };

static void window_open(unsigned int vcpu, void *udata)
{
    (void)vcpu; (void)udata;
    st.opened_at = st.executed;
    st.open = 1;
}

static void window_close(unsigned int vcpu, void *udata)
{
    (void)vcpu; (void)udata;
    if (!st.open)
        return;
    uint64_t count = st.executed - st.opened_at;
    st.open = 0;
    if (st.verbose) {
        char line[80];
        snprintf(line, sizeof line, "insncount: window %" PRIu64 " %" PRIu64 "\n", st.n, count);
        qemu_plugin_outs(line);
    }
    st.n++;
    st.sum += count;
    if (count < st.min) st.min = count;
    if (count > st.max) st.max = count;
}

/* Blocks without a marker get one inline add per execution; a block holding a marker is
 * counted instruction by instruction, so the window edges fall on exact instructions (the
 * marker callbacks run before their instruction's own add). */
static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    int marked = 0;
    for (size_t i = 0; i < n && !marked; i++) {
        uint64_t pc = qemu_plugin_insn_vaddr(qemu_plugin_tb_get_insn(tb, i));
        marked = pc == st.mark_start || pc == st.mark_stop;
    }
    if (!marked) {
        qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &st.executed, n);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t pc = qemu_plugin_insn_vaddr(insn);
        if (pc == st.mark_start)
            qemu_plugin_register_vcpu_insn_exec_cb(insn, window_open, QEMU_PLUGIN_CB_NO_REGS, NULL);
        else if (pc == st.mark_stop)
            qemu_plugin_register_vcpu_insn_exec_cb(insn, window_close, QEMU_PLUGIN_CB_NO_REGS, NULL);
        qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &st.executed, 1);
    }
}

static void at_exit_report(qemu_plugin_id_t id, void *udata)
{
    (void)id; (void)udata;
    char line[160];
    snprintf(line, sizeof line, "insncount: total %" PRIu64 "\n", st.executed);
    qemu_plugin_outs(line);
    if (st.mark_start != UINT64_MAX) {
        snprintf(line, sizeof line, "insncount: windows %" PRIu64 " sum %" PRIu64 " min %" PRIu64 " max %" PRIu64 "\n",
                 st.n, st.sum, st.n ? st.min : 0, st.max);
        qemu_plugin_outs(line);
    }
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
            fprintf(stderr, "insncount: unknown argument '%s' (start=ADDR stop=ADDR verbose=on)\n", a);
            return -1;
        }
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
    qemu_plugin_register_atexit_cb(id, at_exit_report, NULL);
    return 0;
}
