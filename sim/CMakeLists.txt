# powderflow::sim depends on powderflow::io only.
