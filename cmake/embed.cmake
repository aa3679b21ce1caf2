# Writes file IN as a C++ raw string literal to OUT (the shaders and the layout the GPU path compiles).
file(READ ${IN} content)
file(WRITE ${OUT} "R\"brume_embed(${content})brume_embed\"\n")
