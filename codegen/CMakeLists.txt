# codegen: modules add themselves here.
