    .section .rodata.snap, "a"
    .balign 4
    .global plain_start, plain_end, signed_start, signed_end, fixed_start, fixed_end
plain_start:
    .incbin "pendulum.lawer"
plain_end:
    .balign 4
signed_start:
    .incbin "signed/pendulum.lawer"
signed_end:
    .balign 4
fixed_start:
    .incbin "quantized/pendulum.lawer"
fixed_end:
    .section .note.GNU-stack, "", %progbits
