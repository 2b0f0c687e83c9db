/**
 * @file xcp_memory.c
 * @brief XCP on CAN slave, see xcp.h: the address space's access check (an access must lie
 *        wholly inside the objects of the table) and the Intel byte order of packet fields,
 *        which the session (xcp.c) and the DAQ lists (xcp_daq.c) both use. It calls neither.
 */
#include "xcp.h"

#include "xcp_internal.h"

/* Intel byte order, see xcp_internal.h. */
void xcp_put32(uint8_t *p, uint32_t v)
{
    for (unsigned i = 0U; i < 4U; i++) {
        p[i] = (uint8_t)(v >> (8U * i));
    }
}

/* Are bytes [addr, addr + len) all inside objects with the given access? addr is an offset
 * into the memory (xcp_offset of the master's address), as the objects' are. Contiguous
 * objects may be spanned; a zero length is never inside. UPLOAD, DOWNLOAD (xcp.c) and
 * WRITE_DAQ (xcp_daq.c) check with it. */
bool xcp_inside(const xcp_t *x, uint32_t addr, uint32_t len, uint8_t access)
{
    uint32_t pos = addr;
    const uint64_t end = (uint64_t)addr + len;
    bool found = (len > 0U);
    while (found && ((uint64_t)pos < end)) {
        found = false;
        for (uint16_t i = 0U; (i < x->cfg.n_objects) && !found; i++) {
            const xcp_object_t *o = &x->cfg.objects[i];
            const uint64_t o_end = (uint64_t)o->addr + o->size;
            if (((o->access & access) != 0U) && (pos >= o->addr) && ((uint64_t)pos < o_end) &&
                (o_end <= x->cfg.memory_size)) {
                found = true;
                pos = (o_end >= end) ? (uint32_t)end : (uint32_t)o_end;
            }
        }
    }
    return found && ((uint64_t)pos >= end);
}
