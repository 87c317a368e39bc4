"""What naodyn runs end to end: one closed-loop walk with its files and summary (``walk``), and the balance
comparison of patterns and models and the (f_c, T1) search (``balance``)."""
