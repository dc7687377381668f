# every operator once
X = A over B; Y = A in B; Z = A out B; W = A atop B
V = A xor B; U = A plus B; T = A under B; S = A held-out-by C
R = clear(A, B) over src(A, B) over dst(A, B) over dst_over(A, B)
Q = dst_in(A, B) over dst_out(A, B) over dst_atop(A, B)
X over Y over Z over W over V over U over T over S over R over Q over C
