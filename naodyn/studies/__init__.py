"""What naodyn runs end to end: one closed-loop walk with its files (``walk``) and the balance comparison and
parameter search (``balance``)."""
