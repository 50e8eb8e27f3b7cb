/* The fixed-point pendulum fixture, for the minimal library's refusal check (-Wa,-I). */
    .section .rodata.fixed_point, "a"
    .balign 4
    .global fixed_point_start, fixed_point_end
fixed_point_start:
    .incbin "quantized/pendulum.lawer"
fixed_point_end:
    .section .note.GNU-stack, "", %progbits
