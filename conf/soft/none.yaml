# No soft runs: Figure 4 without its Appendix C variant.
