/*
 * insnprofile.c - the instruction counter of insncount.c (same arguments, same "insncount:" log
 * lines, so `peristalsis pil` takes it as its plugin: PERISTALSIS_QEMU_PLUGIN=.../insnprofile.so)
 * that also counts, per guest address, the instructions executed inside the marker windows. At
 * exit it writes "ADDR COUNT" lines (ADDR in hex, Thumb bit clear) to $INSN_PROFILE (default
 * insnprofile.txt in QEMU's working directory). scripts/firmware-profile.sh runs it on a PIL run
 * and sums the counts by function (llvm-symbolizer-16). Slower than insncount.c: a callback per
 * instruction. Built by scripts/firmware-setup.sh next to insncount.so.
 */
#include "plugin.h"

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

/* Guest addresses seen, open addressing (a firmware has a few thousand instructions). */
#define SLOTS (1u << 16)
static struct slot { uint64_t pc, count; int used; } slots[SLOTS];

static struct {
    struct marker_args marks;      /* the window's start/stop addresses, verbose */
    uint64_t in_window;            /* instructions executed in the open window */
    int open;
    uint64_t n, sum, min, max, total;
} st = { .marks = { .start = UINT64_MAX, .stop = UINT64_MAX }, .min = UINT64_MAX };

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
    if (s->pc == st.marks.start) { st.open = 1; st.in_window = 0; }
    if (s->pc == st.marks.stop && st.open) {
        st.open = 0;
        if (st.marks.verbose) {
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
    return install_marker_plugin("insnprofile", id, argc, argv, &st.marks, on_translate, at_exit_report);
}
