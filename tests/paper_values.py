"""The papers' figures (and MODEL-NOTES' corrected readings) that tests compare with."""

# MODEL-NOTES, paper 1, item 6: J_ISE (m^2 s), J_E (J) from chi0w with the corrected readings
NOTES_FOURIER = {0.05: (3.788e6, 4.877e4), 0.50: (3.854e6, 4.620e4), 0.95: (4.430e6, 4.430e4)}
# paper 1, Table 2: the reference (switching) law from chi0w
PAPER_SWITCHING = (5.1006e6, 5.3712e4)
