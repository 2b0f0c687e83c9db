/** @file crc8.c @brief CRC-8/SAE-J1850, see crc8.h. */
#include "crc8.h"

uint8_t crc8_update(uint8_t crc, const uint8_t *data, size_t len)
{
    uint8_t c = crc;
    for (size_t i = 0U; i < len; i++) {
        c = (uint8_t)(c ^ data[i]);
        for (unsigned b = 0U; b < 8U; b++) {
            c = ((c & 0x80U) != 0U) ? (uint8_t)((uint8_t)(c << 1U) ^ 0x1DU) : (uint8_t)(c << 1U);
        }
    }
    return c;
}

uint8_t crc8_final(uint8_t crc)
{
    return (uint8_t)(crc ^ 0xFFU);
}

uint8_t crc8(const uint8_t *data, size_t len)
{
    return crc8_final(crc8_update(CRC8_INIT, data, len));
}
