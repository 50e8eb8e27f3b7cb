/* The pendulum fixture in flash (the path is given with -Wa,-I). */
    .section .rodata.snapshot, "a"
    .balign 4
    .global snapshot_start, snapshot_end
snapshot_start:
    .incbin "pendulum.lawer"
snapshot_end:
    .section .rodata.expected, "a"
    .global expected_return
expected_return:
    .incbin "pendulum.return.txt"
    .byte 0
    .section .note.GNU-stack, "", %progbits
