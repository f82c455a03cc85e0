"""The simulated classroom behind `uwbloc classroom --sim N` and `uwbloc bench classroom`: the
room and one arena per Crazyflie with its motion-capture cameras (world.py), the teacher and N
station processes on loopback (session.py), and the faults of a course, caused and timed
(faults.py). It imports the simulator, so only the command line, the benchmark and the tests
import it; the classroom itself (`uwbloc.classroom`) never does."""
