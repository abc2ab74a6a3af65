# hal: modules add themselves here.
