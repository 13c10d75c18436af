# powderflow::analysis depends on powderflow::io only.
