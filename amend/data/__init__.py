"""ETH-UCY data: raw files, fold samples, difficulty, batches."""

T_HIST = 8  # observed steps, t-7..t
T_PRED = 12  # predicted steps, t+1..t+12
DT_S = 0.4  # seconds per step once frames are divided by 10
