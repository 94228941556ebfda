# armbench_server: being written
