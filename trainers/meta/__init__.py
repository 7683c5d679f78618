"""MetaQWeb (paper section 5): RRND, the instruction env, INET training and the meta-trainer."""
