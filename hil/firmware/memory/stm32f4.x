/* STM32F4 (the F401/F411 parts of Nucleo and Black Pill boards: 512K flash, 128K SRAM; the
   F405/F407 have 1M flash, 128K + 64K CCM, and work with this map too, using less of it).
   Flash at 0x0800_0000 (aliased at 0 only when booting from it), SRAM at 0x2000_0000.
   Chosen by `--features board-stm32f4`; a board of your own: PERISTALSIS_MEMORY_X=path/memory.x. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
