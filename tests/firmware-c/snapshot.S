/* The snapshot the firmware flies, in flash, and the host's return on it (the paths are
   given with -Wa,-I; -DLAWER_SNAPSHOT_FILE and -DLAWER_RETURN_FILE choose another fixture
   than the pendulum's). */
#ifndef LAWER_SNAPSHOT_FILE
#define LAWER_SNAPSHOT_FILE "pendulum.lawer"
#define LAWER_RETURN_FILE "pendulum.return.txt"
#endif
    .section .rodata.snapshot, "a"
    .balign 4
    .global snapshot_start, snapshot_end
snapshot_start:
    .incbin LAWER_SNAPSHOT_FILE
snapshot_end:
    .section .rodata.expected, "a"
    .global expected_return
expected_return:
    .incbin LAWER_RETURN_FILE
    .byte 0
    .section .note.GNU-stack, "", %progbits
