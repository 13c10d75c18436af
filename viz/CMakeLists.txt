# powderflow::viz depends on powderflow::io only.
