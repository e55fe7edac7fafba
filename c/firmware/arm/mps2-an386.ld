/* qemu-system-arm -M mps2-an386 (Cortex-M4F): 4 MB of code SRAM at 0, 4 MB of data SRAM. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
INCLUDE RumboSections.ld
