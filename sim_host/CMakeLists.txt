# sim_host: modules add themselves here.
